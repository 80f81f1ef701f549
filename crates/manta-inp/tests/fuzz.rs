//! Deterministic mutation fuzzing of the deck reader, the model builders and (for small decks,
//! with a few increments) the step runner: valid small decks (those of the manta-inp tests and
//! of manta-verify's verification decks) get lines deleted, duplicated, swapped, numbers replaced
//! by huge, negative, NaN or infinite values, ids by 0 / negative / 2^63, truncation, junk
//! keywords and parameters. Every case must give `Ok` or `Err`, never a panic, within a time
//! and memory budget: the test binary's allocator refuses any single allocation above
//! 512 MiB and more than 2 GiB live (the process then aborts, failing the test), and the whole
//! loop must end in a bounded time.
//!
//! Why not proptest: the budget is a fixed number of cases in a few seconds and a failing
//! case is reproduced from its number (the failure message names it; [`case_deck`] rebuilds
//! its deck); shrinking multi-kilobyte decks would cost more than it tells.

use std::alloc::{GlobalAlloc, Layout, System};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};

use manta_inp::{parse_str, run::build_step, run::run_deck, Deck};

// ---- a bounded allocator ---------------------------------------------------------------

const MAX_ALLOCATION: usize = 512 << 20;
const MAX_LIVE: usize = 2 << 30;

struct Bounded;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Bounded {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let size = layout.size();
        let live = LIVE.fetch_add(size, Ordering::Relaxed) + size;
        if size > MAX_ALLOCATION || live > MAX_LIVE {
            LIVE.fetch_sub(size, Ordering::Relaxed);
            return std::ptr::null_mut();
        }
        PEAK.fetch_max(live, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Bounded = Bounded;

// ---- seeds -----------------------------------------------------------------------------

fn shell_plate(kind: &str, n: usize) -> String {
    let mut s = String::from("*HEADING\nfuzz plate\n*NODE, NSET=ALL\n");
    let m = n + 1;
    for j in 0..m {
        for i in 0..m {
            s.push_str(&format!("{}, {}., {}., 0.\n", 1 + i + m * j, i, j));
        }
    }
    s.push_str(&format!("*ELEMENT, TYPE={kind}, ELSET=PLATE\n"));
    let mut e = 0;
    for j in 0..n {
        for i in 0..n {
            let a = 1 + i + m * j;
            if kind == "S3" {
                e += 1;
                s.push_str(&format!("{e}, {}, {}, {}\n", a, a + 1, a + m + 1));
                e += 1;
                s.push_str(&format!("{e}, {}, {}, {}\n", a, a + m + 1, a + m));
            } else {
                e += 1;
                s.push_str(&format!(
                    "{e}, {}, {}, {}, {}\n",
                    a,
                    a + 1,
                    a + m + 1,
                    a + m
                ));
            }
        }
    }
    s.push_str(&format!(
        "*NSET, NSET=ROOT, GENERATE\n1, {}, {m}\n*NSET, NSET=TIP, GENERATE\n{m}, {}, {m}\n",
        1 + m * n,
        m * m
    ));
    s
}

/// Shell decks with most keywords: amplitudes, damping, sections, surfaces, boundaries of
/// every form, static (automatic, DIRECT, RIKS), dynamic and frequency steps, outputs.
fn shell_kitchen_sink() -> String {
    shell_plate("S4R", 3)
        + "*ELSET, ELSET=E1\n1\n*NSET, NSET=MID\n6, 7\n\
*MATERIAL, NAME=M\n*ELASTIC, TYPE=ISOTROPIC\n1000., 0.3\n*DENSITY\n1e-9\n*DAMPING, ALPHA=2., BETA=1e-5\n\
*SHELL SECTION, ELSET=PLATE, MATERIAL=M, OFFSET=0\n0.2\n\
*AMPLITUDE, NAME=A1, TIME=TOTAL TIME\n0., 0., 0.5, 0.5, 1., 1.\n\
*SURFACE, NAME=TOP, TYPE=ELEMENT\nE1, SPOS\n\
*BOUNDARY\nROOT, ENCASTRE\n\
*STEP, NLGEOM, INC=4, NAME=load\n*STATIC\n0.5, 1., 1e-5, 0.5\n*CLOAD, AMPLITUDE=A1\nTIP, 3, -0.01\n\
*DLOAD, AMPLITUDE=A1\nPLATE, GRAV, 9810., 0., 0., -1.\n*NODE PRINT, NSET=TIP, FREQUENCY=1, TOTALS=YES\nU, RF\n*NODE FILE\nU\n*EL PRINT\nS\n*END STEP\n\
*STEP\n*FREQUENCY\n3, 0.\n*END STEP\n\
*STEP, NLGEOM, INC=3\n*DYNAMIC, ALPHA=-0.1\n1e-4, 3e-4, 1e-6, 1e-4\n*CLOAD, OP=NEW\nTIP, 3, -0.02\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n\
*STEP, NLGEOM, INC=3\n*STATIC, RIKS\n0.1, 1., 1e-5, 0.5, 2.\n*CLOAD\nTIP, 3, -0.03\n*END STEP\n"
}

fn shell_pressure() -> String {
    shell_plate("S3", 2)
        + "*MATERIAL, NAME=M\n*ELASTIC\n1000., 0.3\n*SHELL SECTION, ELSET=PLATE, MATERIAL=M\n0.1\n\
*NSET, NSET=EDGE\n1, 2, 3, 4, 6, 7, 8, 9\n*SURFACE, NAME=S, TYPE=ELEMENT\nPLATE, SPOS\n*BOUNDARY\nEDGE, 1, 3\nROOT, XSYMM\n\
*STEP, NLGEOM, INC=3\n*STATIC, DIRECT\n0.5, 1.\n*DLOAD\nPLATE, P, 1e-4\n*BOUNDARY, OP=NEW\nEDGE, PINNED\n*END STEP\n\
*STEP, INC=3\n*STATIC\n1., 1.\n*DSLOAD\nS, P, 1e-4\n*END STEP\n"
}

/// One C3D10 with faces, pressures, gravity, a frequency step.
fn solid() -> String {
    let corners = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let edges = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)];
    let mut s = String::from("*NODE, NSET=ALL\n");
    for (k, c) in corners.iter().enumerate() {
        s.push_str(&format!("{}, {:?}, {:?}, {:?}\n", k + 1, c[0], c[1], c[2]));
    }
    for (m, &(a, b)) in edges.iter().enumerate() {
        let x: [f64; 3] = std::array::from_fn(|i| 0.5 * (corners[a][i] + corners[b][i]));
        s.push_str(&format!("{}, {:?}, {:?}, {:?}\n", m + 5, x[0], x[1], x[2]));
    }
    s + "*ELEMENT, TYPE=C3D10, ELSET=E\n1, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10\n\
*NSET, NSET=BASE\n1, 2, 3, 5, 6, 7\n*MATERIAL, NAME=M\n*ELASTIC\n1000., 0.3\n*DENSITY\n1e-9\n\
*SOLID SECTION, ELSET=E, MATERIAL=M\n*SURFACE, NAME=S, TYPE=ELEMENT\n1, S2\nE, S3\n\
*BOUNDARY\nBASE, 1, 3\n*STEP, NLGEOM, INC=3\n*STATIC\n0.5, 1.\n*CLOAD\n4, 3, -0.01\n\
*DLOAD\n1, P1, 0.001\nE, GRAV, 9810., 0., 0., -1.\n*NODE PRINT\nU, RF\n*END STEP\n\
*STEP, INC=3\n*STATIC\n1., 1.\n*DSLOAD\nS, P, 0.001\n*END STEP\n*STEP\n*FREQUENCY\n2\n*END STEP\n"
}

fn seeds() -> Vec<(&'static str, String)> {
    let mut v = vec![
        (
            "s3 plate",
            shell_plate("S3", 2)
                + "*MATERIAL, NAME=M\n*ELASTIC\n1000., 0.3\n*SHELL SECTION, ELSET=PLATE, MATERIAL=M\n0.1\n*BOUNDARY\nROOT, ENCASTRE\n*STEP\n*STATIC\n1., 1.\n*CLOAD\nTIP, 3, -1e-4\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n",
        ),
        ("shell kitchen sink", shell_kitchen_sink()),
        ("shell pressure", shell_pressure()),
        ("c3d10", solid()),
        (
            "s6",
            "*NODE\n1,0,0,0\n2,2,0,0\n3,0,2,0\n4,1,0,0\n5,1,1,0\n6,0,1,0\n*ELEMENT, TYPE=S6, ELSET=E\n1, 1, 2, 3, 4, 5, 6\n*MATERIAL, NAME=M\n*ELASTIC\n1000., 0.3\n*SHELL SECTION, ELSET=E, MATERIAL=M\n0.1\n*BOUNDARY\n1, ENCASTRE\n2, 1, 3\n*STEP\n*STATIC\n1., 1.\n*CLOAD\n3, 3, -1e-4\n*END STEP\n".to_string(),
        ),
    ];
    if let Ok(d) = manta_verify::decks::scordelis_lo(6.0) {
        v.push(("scordelis-lo", d));
    }
    if let Ok(d) = manta_verify::decks::cantilever_end_shear(1.0) {
        v.push(("cantilever end shear", d));
    }
    v
}

// ---- mutations -------------------------------------------------------------------------

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        // splitmix64
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a>(&mut self, list: &[&'a str]) -> &'a str {
        list[self.below(list.len())]
    }
}

const NUMBERS: [&str; 22] = [
    "1e308",
    "-1e308",
    "1e400",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "0",
    "-0.0",
    "-1",
    "1e-320",
    "4000000000",
    "9223372036854775807",
    "-9223372036854775808",
    "99999999999999999999",
    "2147483648",
    "",
    "x",
    "1.5",
    "1d3",
    "0.5e",
    "é",
];

const KEYWORDS: [&str; 24] = [
    "*FOO",
    "*",
    "**",
    "*NODE",
    "*NODE, NSET=",
    "*ELEMENT, TYPE=C3D10",
    "*ELEMENT, TYPE=S3, ELSET=PLATE",
    "*NSET, NSET=A, GENERATE",
    "*ELSET, ELSET=PLATE, GENERATE",
    "*STEP",
    "*STEP, INC=0",
    "*END STEP",
    "*STATIC",
    "*STATIC, RIKS",
    "*DYNAMIC, DIRECT",
    "*FREQUENCY",
    "*INCLUDE, INPUT=nothere.inc",
    "*MATERIAL, NAME=M",
    "*SHELL SECTION, ELSET=PLATE, MATERIAL=M",
    "*SOLID SECTION, ELSET=E, MATERIAL=M",
    "*BOUNDARY, OP=NEW",
    "*AMPLITUDE, NAME=A1",
    "*SURFACE, NAME=S",
    "*PREPRINT, ECHO=NO",
];

const PARAMS: [&str; 12] = [
    ", FOO=1",
    ", GENERATE",
    ", NLGEOM=MAYBE",
    ", INC=99999999999999999999",
    ", INC=2",
    ", OP=NEW",
    ", AMPLITUDE=NONE",
    ", AMPLITUDE=A1",
    ", TYPE=S9",
    ", NSET",
    ", =",
    ",,,",
];

const DATA: [&str; 10] = [
    ",,,,",
    "1, 2, 3",
    "1, 4000000000, 1",
    "A, B",
    "ALL, ENCASTRE",
    "1, 1, 6, 1e308",
    "999, 3, 1.",
    "1, 0., 0., 0.",
    "1, P3, 1.",
    "0., 0., 1., 1., 0.5",
];

fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..1 + rng.below(2) {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        let k = rng.below(n);
        match rng.below(9) {
            0 => {
                lines.remove(k);
            }
            1 => {
                let l = lines[k].clone();
                lines.insert(k, l);
            }
            2 => lines.swap(k, rng.below(n)),
            3 | 4 => {
                // replace one comma-separated field (a number, an id, a name)
                let mut fields: Vec<String> = lines[k].split(',').map(str::to_string).collect();
                let f = rng.below(fields.len());
                fields[f] = format!(" {}", rng.pick(&NUMBERS));
                lines[k] = fields.join(",");
            }
            5 => {
                let cut = rng.below(text.len().max(1));
                let mut s: String = lines.join("\n");
                let mut c = cut.min(s.len());
                while !s.is_char_boundary(c) {
                    c -= 1;
                }
                s.truncate(c);
                lines = s.lines().map(str::to_string).collect();
            }
            6 => lines.insert(k, rng.pick(&KEYWORDS).to_string()),
            7 => {
                if lines[k].starts_with('*') && !lines[k].starts_with("**") {
                    lines[k].push_str(rng.pick(&PARAMS));
                } else {
                    lines.insert(k, rng.pick(&DATA).to_string());
                }
            }
            _ => {
                // a line moved to another place (a data line into another card)
                let l = lines.remove(k);
                let to = rng.below(lines.len() + 1);
                lines.insert(to, l);
            }
        }
    }
    lines.join("\n") + "\n"
}

/// Small enough to run: few nodes, and the increments capped.
fn runnable(deck: &mut Deck) -> bool {
    for s in &mut deck.steps {
        s.max_increments = s.max_increments.min(3);
    }
    deck.nodes.len() <= 60
}

/// Parses, builds every step's model, and runs small decks; panics are caught and counted.
fn exercise(text: &str) -> Result<(&'static str, bool), String> {
    let out = catch_unwind(AssertUnwindSafe(|| {
        let Ok(mut deck) = parse_str(text, "fuzz.inp") else {
            return ("parse error", false);
        };
        for k in 0..deck.steps.len() {
            if build_step(&deck, k).is_err() {
                return ("build error", false);
            }
        }
        if !runnable(&mut deck) {
            return ("built", false);
        }
        match run_deck(&deck) {
            Ok(_) => ("ran", true),
            Err(_) => ("run error", true),
        }
    }));
    out.map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "panic".into())
    })
}

/// Mutated decks run by [`mutated_decks_never_panic`].
const CASES: usize = 6_000;

/// The seed name and mutated deck of fuzz case `case`.
fn case_deck(seeds: &[(&'static str, String)], case: usize) -> (&'static str, String) {
    let mut rng = Rng(0x006d_616e_7461 ^ (case as u64).wrapping_mul(0x2545_f491_4f6c_dd1d));
    let (name, seed) = &seeds[case % seeds.len()];
    (name, mutate(seed, &mut rng))
}

#[test]
fn mutated_decks_never_panic() {
    let cases = CASES;
    let seeds = seeds();
    // the seeds themselves are valid
    for (name, text) in &seeds {
        let deck = parse_str(text, name).unwrap_or_else(|e| panic!("seed {name}: {e}"));
        for k in 0..deck.steps.len() {
            build_step(&deck, k).unwrap_or_else(|e| panic!("seed {name} step {k}: {e}"));
        }
    }
    let start = std::time::Instant::now();
    std::panic::set_hook(Box::new(|_| {}));
    let mut outcomes: std::collections::BTreeMap<&str, usize> = Default::default();
    let mut failures = Vec::new();
    let mut ran = 0;
    for case in 0..cases {
        let (name, text) = case_deck(&seeds, case);
        let t = std::time::Instant::now();
        match exercise(&text) {
            Ok((what, solved)) => {
                *outcomes.entry(what).or_default() += 1;
                ran += solved as usize;
            }
            Err(p) => failures.push(format!("case {case} ({name}): panic: {p}")),
        }
        let dt = t.elapsed().as_secs_f64();
        if dt > 2.0 {
            failures.push(format!("case {case} ({name}): took {dt:.1} s"));
        }
    }
    let _ = std::panic::take_hook();
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{cases} mutated decks from {} seeds in {wall:.2} s: {outcomes:?} ({ran} run through run_deck); peak live heap {:.1} MiB",
        seeds.len(),
        PEAK.load(Ordering::Relaxed) as f64 / (1 << 20) as f64
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(wall < 60.0, "the fuzz loop took {wall} s");
}
