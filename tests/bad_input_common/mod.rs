//! The machinery of the bad-input matrix (`tests/bad_input.rs`): the input
//! kinds (rows), the expected outcomes, the cells and their checker, a
//! runner that turns a panic into a cell failure, the printed summary, and
//! references of the documented formulas that derive the expected values.
//!
//! # Where the expected outcomes come from
//!
//! Every expectation is written from the crate's documentation (the
//! "Bad input" table of the crate docs and each function's own docs): a
//! typed error naming the argument, NaN propagated, a defined clamp, a debug
//! assertion of a precondition, or "unspecified" where the docs say so.
//! Where a value is expected, it is the documented formula evaluated in
//! `f64` by the references at the end of this file, with every documented
//! intermediate (each cosine, `R·V`, `N·H`, `x^α`, each term) rounded to the
//! scalar type under test. That rounding is what makes the *class* of a
//! result (finite, `±∞`, NaN) right for huge inputs: an `f32` cosine beyond
//! `f32::MAX` is `+∞` in the code, so it is in the reference too. Values are
//! compared loosely ([`approx_eq`]): this matrix is about outcomes; the
//! accuracy of finite results is the business of the other suites.

#![allow(dead_code)]

use std::cell::Cell as StdCell;
use std::fmt::Write as _;
use std::panic::{self, AssertUnwindSafe};
use std::sync::{mpsc, Arc, Once};
use std::thread;
use std::time::Duration;

use shading::{Error, Real, Vector3};

/// A 3-vector in `f64`, the tests' neutral form.
pub type V3 = [f64; 3];

// ---------------------------------------------------------------------------
// The scalar types
// ---------------------------------------------------------------------------

/// What the matrix needs to know about `f32` and `f64` beyond [`Real`].
pub trait TestReal: Real {
    /// `"f32"` or `"f64"`.
    const NAME: &'static str;
    /// The largest finite value.
    const MAX: f64;
    /// The smallest positive subnormal.
    const TINY: f64;
    /// The smallest positive normal value.
    const MIN_NORMAL: f64;
    /// The significand's bits `p` (24, 53).
    const DIGITS: i32;
    /// The exponent of `MAX` plus 1, and of `TINY` (`2^MAX_EXP` overflows).
    const MAX_EXP: i32;
    const TINY_EXP: i32;
    /// The sentinel the outputs are filled with before a call that must not
    /// write them: a normal number no computation here produces.
    fn sentinel() -> Self;
    /// Bits of `self`, to compare outputs exactly.
    fn bits(self) -> u64;
}

impl TestReal for f32 {
    const NAME: &'static str = "f32";
    const MAX: f64 = f32::MAX as f64;
    const TINY: f64 = f32::from_bits(1) as f64;
    const MIN_NORMAL: f64 = f32::MIN_POSITIVE as f64;
    const DIGITS: i32 = 24;
    const MAX_EXP: i32 = 128;
    const TINY_EXP: i32 = -149;
    fn sentinel() -> Self {
        f32::from_bits(0xC0DE_D00D)
    }
    fn bits(self) -> u64 {
        u64::from(self.to_bits())
    }
}

impl TestReal for f64 {
    const NAME: &'static str = "f64";
    const MAX: f64 = f64::MAX;
    const TINY: f64 = f64::from_bits(1);
    const MIN_NORMAL: f64 = f64::MIN_POSITIVE;
    const DIGITS: i32 = 53;
    const MAX_EXP: i32 = 1024;
    const TINY_EXP: i32 = -1074;
    fn sentinel() -> Self {
        f64::from_bits(0xC0DE_D00D_C0DE_D00D)
    }
    fn bits(self) -> u64 {
        self.to_bits()
    }
}

/// `x` rounded to `T` (overflow gives `±∞`, as the code's arithmetic does).
pub fn r<T: Real>(x: f64) -> f64 {
    T::from_f64(x).to_f64()
}

/// The glam vector of `T` with components `a`, rounded.
pub fn vec<T: Real>(a: V3) -> T::Vec3 {
    <T::Vec3 as Vector3>::new(T::from_f64(a[0]), T::from_f64(a[1]), T::from_f64(a[2]))
}

/// The aligned glam vector of `T` with components `a`, rounded.
pub fn veca<T: Real>(a: V3) -> T::Vec3A {
    <T::Vec3A as Vector3>::new(T::from_f64(a[0]), T::from_f64(a[1]), T::from_f64(a[2]))
}

/// The components of a glam vector, widened.
pub fn unvec<V: Vector3>(v: V) -> V3 {
    let [x, y, z] = v.to_array();
    [x.to_f64(), y.to_f64(), z.to_f64()]
}

/// `a` with its components rounded to `T`.
pub fn round3<T: Real>(a: V3) -> V3 {
    [r::<T>(a[0]), r::<T>(a[1]), r::<T>(a[2])]
}

pub fn scale3(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

// ---------------------------------------------------------------------------
// The rows: kinds of bad input
// ---------------------------------------------------------------------------

/// A kind of bad input: one row of the matrix.
///
/// For a **scalar** argument the first seven rows are the value itself. For
/// a **vector** argument they replace the `z` component of the argument's
/// usual value (the normal's axis, so the value reaches every cosine), and
/// [`Row::ZeroVec`], [`Row::Long`], [`Row::Short`] are the zero vector and
/// the usual vector scaled by 2 and by ½. [`Row::AtLimit`] and
/// [`Row::PastLimit`] are each argument's own boundary: a parameter's range
/// end and just past it; for directions, exactly on the horizon (a cosine
/// of 0) and below it. The last three rows are about slices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Row {
    Nan,
    PosInf,
    NegInf,
    PosZero,
    NegZero,
    Subnormal,
    Max,
    ZeroVec,
    Long,
    Short,
    AtLimit,
    PastLimit,
    Empty,
    Unequal,
    Offsets,
}

impl Row {
    pub const ALL: [Row; 15] = [
        Row::Nan,
        Row::PosInf,
        Row::NegInf,
        Row::PosZero,
        Row::NegZero,
        Row::Subnormal,
        Row::Max,
        Row::ZeroVec,
        Row::Long,
        Row::Short,
        Row::AtLimit,
        Row::PastLimit,
        Row::Empty,
        Row::Unequal,
        Row::Offsets,
    ];

    /// The rows that are a special floating-point value.
    pub const SPECIAL: [Row; 7] = [
        Row::Nan,
        Row::PosInf,
        Row::NegInf,
        Row::PosZero,
        Row::NegZero,
        Row::Subnormal,
        Row::Max,
    ];

    /// The rows of a vector argument.
    pub const VECTOR: [Row; 12] = [
        Row::Nan,
        Row::PosInf,
        Row::NegInf,
        Row::PosZero,
        Row::NegZero,
        Row::Subnormal,
        Row::Max,
        Row::ZeroVec,
        Row::Long,
        Row::Short,
        Row::AtLimit,
        Row::PastLimit,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Row::Nan => "NaN",
            Row::PosInf => "+inf",
            Row::NegInf => "-inf",
            Row::PosZero => "+0",
            Row::NegZero => "-0",
            Row::Subnormal => "sub",
            Row::Max => "MAX",
            Row::ZeroVec => "zero",
            Row::Long => "long",
            Row::Short => "short",
            Row::AtLimit => "at",
            Row::PastLimit => "past",
            Row::Empty => "empty",
            Row::Unequal => "uneq",
            Row::Offsets => "offs",
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            Row::Nan => "NaN",
            Row::PosInf => "+∞",
            Row::NegInf => "−∞",
            Row::PosZero => "+0 (vectors: in z)",
            Row::NegZero => "−0 (vectors: in z)",
            Row::Subnormal => "the smallest subnormal (vectors: in z)",
            Row::Max => "the largest finite value (vectors: in z)",
            Row::ZeroVec => "the zero vector",
            Row::Long => "a non-unit vector, |v| = 2",
            Row::Short => "a non-unit vector, |v| = ½",
            Row::AtLimit => "exactly at the argument's limit (directions: on the horizon)",
            Row::PastLimit => "just past the limit (directions: below the horizon)",
            Row::Empty => "empty slices",
            Row::Unequal => "slices of unequal lengths",
            Row::Offsets => "sub-slices at every offset 0..64 bytes",
        }
    }

    /// The special value of this row in `T`, widened; `None` for the others.
    pub fn special<T: TestReal>(self) -> Option<f64> {
        Some(match self {
            Row::Nan => f64::NAN,
            Row::PosInf => f64::INFINITY,
            Row::NegInf => f64::NEG_INFINITY,
            Row::PosZero => 0.0,
            Row::NegZero => -0.0,
            Row::Subnormal => T::TINY,
            Row::Max => T::MAX,
            _ => return None,
        })
    }

    /// `true` for the rows that give a vector argument a length other than
    /// 1 (every vector row but NaN, which the unit check lets through, and
    /// the limits, which are unit directions).
    pub fn breaks_unit(self) -> bool {
        !matches!(self, Row::Nan | Row::AtLimit | Row::PastLimit)
    }
}

/// A vector argument: its usual value and its two limits.
#[derive(Clone, Copy, Debug)]
pub struct VecArg {
    pub base: V3,
    pub at: V3,
    pub past: V3,
}

impl VecArg {
    /// The argument's value in `row` (see [`Row`]); `None` if the row does
    /// not apply to a vector.
    pub fn value<T: TestReal>(&self, row: Row) -> Option<V3> {
        if let Some(s) = row.special::<T>() {
            return Some([self.base[0], self.base[1], s]);
        }
        Some(match row {
            Row::ZeroVec => [0.0; 3],
            Row::Long => scale3(self.base, 2.0),
            Row::Short => scale3(self.base, 0.5),
            Row::AtLimit => self.at,
            Row::PastLimit => self.past,
            _ => return None,
        })
    }
}

// ---------------------------------------------------------------------------
// Observations and expectations
// ---------------------------------------------------------------------------

/// One output of a call, widened.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Item {
    /// A scalar.
    S(f64),
    /// A vector, checked as a whole.
    V(V3),
    /// A flag (a comparison, `converged`, a bitwise-equality check).
    B(bool),
    /// `None` (no sample, no inverse), or an all-zero batch sample.
    Nothing,
    /// A sample: its direction, density, weight (none for a lobe sample)
    /// and `N·L` with the `n` it was drawn for.
    Sample {
        l: V3,
        pdf: f64,
        weight: Option<f64>,
        n_dot_l: f64,
    },
    /// A point `u` of the unit square (an inverse map).
    U([f64; 2]),
}

/// What a cell's call did.
#[derive(Clone, Debug, PartialEq)]
pub enum Observed {
    /// It returned (or returned `Ok`) with these outputs.
    Gave(Vec<Item>),
    /// It returned this error; `untouched` says whether every output still
    /// holds the sentinel it was filled with.
    Failed { error: Error, untouched: bool },
    /// It returned an error of another crate (a deserializer's) with this
    /// message.
    FailedWith(String),
    /// It panicked with this message.
    Panicked(String),
}

/// The expected check of one [`Item`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Check {
    /// A NaN scalar, or a vector with a NaN component (glam's `is_nan`).
    Nan,
    PosInf,
    NegInf,
    /// NaN or `±∞` (a scalar), or a vector with such a component.
    NonFinite,
    /// Finite (every component of a vector).
    Finite,
    /// Within [`approx_eq`] of the value (a scalar).
    Approx(f64),
    /// Equal to the value (`==`, so `−0 == +0`).
    Exact(f64),
    /// The same `f64` bits (for signed zeros).
    Bits(f64),
    /// In `[lo, hi]`.
    InRange(f64, f64),
    /// A vector within [`approx_eq`] of this one, component by component.
    VecApprox(V3),
    /// A finite vector of this length (within [`approx_eq`]).
    Length(f64),
    /// This flag.
    Flag(bool),
    /// `None` (no sample).
    NoSample,
    /// A sample with a density `> 0` and finite, a finite weight `≥ 0` (if
    /// it has one), a unit direction above the surface (`N·L > 0`).
    Sample,
    /// No sample, or one whose density is `> 0` and whose weight (if any)
    /// is finite and `≥ 0`: the structural guarantee of the samplers,
    /// whatever the input.
    SampleOrNone,
    /// Approximately this point of the unit square.
    U([f64; 2]),
    /// `None` or a point of `[0, 1)²`: an inverse map's guarantee.
    UOrNone,
    /// Anything.
    Any,
}

/// The kind of error expected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ErrKind {
    /// [`Error::InvalidParameter`] naming `name` with `value` (NaN matches NaN).
    Invalid { name: &'static str, value: f64 },
    /// [`Error::EnergyGain`].
    EnergyGain,
    /// [`Error::LengthMismatch`] with exactly these fields.
    Mismatch {
        name: &'static str,
        len: usize,
        expected: usize,
    },
    /// A deserializer's error whose message names the argument (as
    /// `` `name` ``), carrying the crate's own message.
    Names(&'static str),
}

/// The documented outcome of a cell.
#[derive(Clone, Debug, PartialEq)]
pub enum Expect {
    /// Returns (`Ok`) with outputs matching these checks, one per item.
    Gives(Vec<Check>),
    /// Returns this error, and every output keeps its sentinel.
    Fails(ErrKind),
    /// A precondition checked by `debug_assert!`: panics (with the crate's
    /// unit-vector message) in debug builds; in release builds the inner
    /// outcome.
    DebugAssert(Box<Expect>),
    /// A documented panic, in every build.
    Panics,
    /// Documented as unspecified: any result, but no panic.
    Unspecified,
}

impl Expect {
    pub fn gives(checks: impl IntoIterator<Item = Check>) -> Self {
        Expect::Gives(checks.into_iter().collect())
    }
    pub fn one(check: Check) -> Self {
        Expect::Gives(vec![check])
    }
    pub fn ok() -> Self {
        Expect::Gives(Vec::new())
    }
    pub fn debug_assert(release: Expect) -> Self {
        Expect::DebugAssert(Box::new(release))
    }
    /// `self` under a debug assertion if `asserted`.
    pub fn asserted_if(self, asserted: bool) -> Self {
        if asserted {
            Expect::debug_assert(self)
        } else {
            self
        }
    }
    pub fn invalid(name: &'static str, value: f64) -> Self {
        Expect::Fails(ErrKind::Invalid { name, value })
    }
    pub fn mismatch(name: &'static str, len: usize, expected: usize) -> Self {
        Expect::Fails(ErrKind::Mismatch {
            name,
            len,
            expected,
        })
    }
}

/// The loose comparison of finite values: `|a − b| ≤ 10⁻⁶ + 10⁻⁴·|b|`.
/// Infinities compare equal to themselves, NaN to NaN.
pub fn approx_eq(a: f64, b: f64) -> bool {
    if a.is_nan() || b.is_nan() {
        return a.is_nan() && b.is_nan();
    }
    if a.is_infinite() || b.is_infinite() {
        return a == b;
    }
    (a - b).abs() <= 1e-6 + 1e-4 * b.abs()
}

/// The class of a reference value: NaN, `±∞`, or approximately the value.
pub fn classify(x: f64) -> Check {
    if x.is_nan() {
        Check::Nan
    } else if x == f64::INFINITY {
        Check::PosInf
    } else if x == f64::NEG_INFINITY {
        Check::NegInf
    } else {
        Check::Approx(x)
    }
}

/// [`classify`] for each value.
pub fn classify_all(xs: impl IntoIterator<Item = f64>) -> Expect {
    Expect::gives(xs.into_iter().map(classify))
}

fn check_item(check: Check, item: &Item) -> bool {
    let vector_all = |v: &V3, f: &dyn Fn(f64) -> bool| v.iter().all(|&x| f(x));
    match (check, item) {
        (Check::Any, _) => true,
        (Check::Nan, Item::S(x)) => x.is_nan(),
        (Check::Nan, Item::V(v)) => v.iter().any(|x| x.is_nan()),
        (Check::PosInf, Item::S(x)) => *x == f64::INFINITY,
        (Check::NegInf, Item::S(x)) => *x == f64::NEG_INFINITY,
        (Check::NonFinite, Item::S(x)) => !x.is_finite(),
        (Check::NonFinite, Item::V(v)) => v.iter().any(|x| !x.is_finite()),
        (Check::Finite, Item::S(x)) => x.is_finite(),
        (Check::Finite, Item::V(v)) => vector_all(v, &|x| x.is_finite()),
        (Check::Approx(e), Item::S(x)) => approx_eq(*x, e),
        (Check::Exact(e), Item::S(x)) => *x == e,
        (Check::Bits(e), Item::S(x)) => x.to_bits() == e.to_bits(),
        (Check::InRange(lo, hi), Item::S(x)) => (lo..=hi).contains(x),
        (Check::VecApprox(e), Item::V(v)) => (0..3).all(|i| approx_eq(v[i], e[i])),
        (Check::Length(e), Item::V(v)) => {
            vector_all(v, &|x| x.is_finite())
                && approx_eq((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(), e)
        }
        (Check::Flag(e), Item::B(b)) => *b == e,
        (Check::NoSample, Item::Nothing) => true,
        (
            Check::Sample,
            Item::Sample {
                l,
                pdf,
                weight,
                n_dot_l,
            },
        ) => {
            let len = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
            *pdf > 0.0
                && pdf.is_finite()
                && weight.is_none_or(|w| w.is_finite() && w >= 0.0)
                && (len - 1.0).abs() < 1e-4
                && *n_dot_l > 0.0
        }
        (Check::SampleOrNone, Item::Nothing) => true,
        (Check::SampleOrNone, Item::Sample { pdf, weight, .. }) => {
            *pdf > 0.0 && weight.is_none_or(|w| w.is_finite() && w >= 0.0)
        }
        (Check::U(e), Item::U(u)) => (0..2).all(|i| (u[i] - e[i]).abs() < 1e-4),
        (Check::UOrNone, Item::Nothing) => true,
        (Check::UOrNone, Item::U(u)) => u.iter().all(|x| (0.0..1.0).contains(x)),
        _ => false,
    }
}

fn error_matches(kind: &ErrKind, error: &Error) -> bool {
    match (kind, error) {
        (
            ErrKind::Invalid { name, value },
            Error::InvalidParameter {
                name: n, value: v, ..
            },
        ) => name == n && (v.to_bits() == value.to_bits() || (v.is_nan() && value.is_nan())),
        (ErrKind::EnergyGain, Error::EnergyGain { .. }) => true,
        (
            ErrKind::Mismatch {
                name,
                len,
                expected,
            },
            Error::LengthMismatch {
                name: n,
                len: l,
                expected: e,
            },
        ) => name == n && len == l && expected == e,
        _ => false,
    }
}

/// The message the crate's unit-vector debug assertion panics with.
pub const UNIT_ASSERTION: &str = "must be a unit vector";

/// Checks `observed` against `expect` in a debug (`debug = true`) or
/// release build; `Err` says what is wrong.
pub fn judge(expect: &Expect, observed: &Observed, debug: bool) -> Result<(), String> {
    match (expect, observed) {
        (Expect::DebugAssert(release), _) => {
            if !debug {
                return judge(release, observed, debug);
            }
            match observed {
                Observed::Panicked(m) if m.contains(UNIT_ASSERTION) => Ok(()),
                Observed::Panicked(m) => Err(format!(
                    "expected the unit-vector debug assertion, panicked with: {m}"
                )),
                other => Err(format!(
                    "expected the unit-vector debug assertion to fire, got {other:?}"
                )),
            }
        }
        (Expect::Panics, Observed::Panicked(_)) => Ok(()),
        (Expect::Panics, other) => Err(format!("expected a documented panic, got {other:?}")),
        (_, Observed::Panicked(m)) => Err(format!("panicked: {m}")),
        (Expect::Unspecified, _) => Ok(()),
        (Expect::Fails(kind), Observed::Failed { error, untouched }) => {
            if !error_matches(kind, error) {
                Err(format!("expected {kind:?}, got the error {error:?}"))
            } else if !untouched {
                Err(format!("returned {error:?} but wrote its outputs"))
            } else {
                Ok(())
            }
        }
        (Expect::Fails(ErrKind::Names(name)), Observed::FailedWith(message)) => {
            if message.contains(&format!("`{name}`")) {
                Ok(())
            } else {
                Err(format!("expected an error naming `{name}`, got: {message}"))
            }
        }
        (Expect::Fails(kind), Observed::FailedWith(message)) => {
            Err(format!("expected {kind:?}, got the error: {message}"))
        }
        (Expect::Fails(kind), Observed::Gave(items)) => {
            Err(format!("expected {kind:?}, returned Ok with {items:?}"))
        }
        (Expect::Gives(_), Observed::Failed { error, .. }) => {
            Err(format!("expected a result, got the error {error:?}"))
        }
        (Expect::Gives(_), Observed::FailedWith(message)) => {
            Err(format!("expected a result, got the error: {message}"))
        }
        (Expect::Gives(checks), Observed::Gave(items)) => {
            if checks.len() != items.len() {
                return Err(format!(
                    "expected {} outputs, got {}: {items:?}",
                    checks.len(),
                    items.len()
                ));
            }
            let bad: Vec<String> = checks
                .iter()
                .zip(items)
                .enumerate()
                .filter(|(_, (c, i))| !check_item(**c, i))
                .map(|(k, (c, i))| format!("output {k}: expected {c:?}, got {i:?}"))
                .collect();
            if bad.is_empty() {
                Ok(())
            } else {
                let shown = bad.len().min(6);
                Err(format!(
                    "{}{}",
                    bad[..shown].join("; "),
                    if bad.len() > shown {
                        format!("; and {} more", bad.len() - shown)
                    } else {
                        String::new()
                    }
                ))
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Cells, the table, the runner
// ---------------------------------------------------------------------------

/// One cell: a column (function and argument), a row (input kind), the
/// documented outcome and the call.
pub struct Cell {
    pub column: String,
    pub row: Row,
    pub expect: Expect,
    pub run: Arc<dyn Fn() -> Observed + Send + Sync>,
    /// Run on a thread of its own with this time limit: for calls that
    /// might not return (a failure of its own, reported as such).
    pub guarded: Option<Duration>,
}

/// The matrix being built.
#[derive(Default)]
pub struct Table {
    pub cells: Vec<Cell>,
    pub columns: Vec<String>,
}

impl Table {
    /// Adds the cell `(column, row)`; a cell added twice is a bug of the table.
    pub fn add(
        &mut self,
        column: &str,
        row: Row,
        expect: Expect,
        run: impl Fn() -> Observed + Send + Sync + 'static,
    ) {
        self.push(column, row, expect, Arc::new(run), None);
    }

    /// As [`add`](Self::add), for a call that might never return: it runs
    /// with a time limit, and not returning fails the cell.
    pub fn add_guarded(
        &mut self,
        column: &str,
        row: Row,
        expect: Expect,
        run: impl Fn() -> Observed + Send + Sync + 'static,
    ) {
        self.push(column, row, expect, Arc::new(run), Some(TIME_LIMIT));
    }

    /// As [`add_guarded`](Self::add_guarded) with the time limit `limit`.
    pub fn add_guarded_within(
        &mut self,
        column: &str,
        row: Row,
        expect: Expect,
        limit: Duration,
        run: impl Fn() -> Observed + Send + Sync + 'static,
    ) {
        self.push(column, row, expect, Arc::new(run), Some(limit));
    }

    fn push(
        &mut self,
        column: &str,
        row: Row,
        expect: Expect,
        run: Arc<dyn Fn() -> Observed + Send + Sync>,
        guarded: Option<Duration>,
    ) {
        if !self.columns.iter().any(|c| c == column) {
            self.columns.push(column.to_string());
        }
        assert!(
            !self
                .cells
                .iter()
                .any(|c| c.column == column && c.row == row),
            "cell ({column}, {}) added twice",
            row.label()
        );
        self.cells.push(Cell {
            column: column.to_string(),
            row,
            expect,
            run,
            guarded,
        });
    }
}

thread_local! {
    /// Set while a cell runs: its panics are results, not noise.
    static IN_CELL: StdCell<bool> = const { StdCell::new(false) };
}

/// Installs (once) a panic hook that stays silent for panics inside cells
/// and otherwise behaves as the default one.
fn install_quiet_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let default = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !IN_CELL.with(StdCell::get) {
                default(info);
            }
        }));
    });
}

/// Runs `f` under `catch_unwind`; a panic becomes [`Observed::Panicked`].
pub fn observe(f: &dyn Fn() -> Observed) -> Observed {
    install_quiet_hook();
    IN_CELL.with(|c| c.set(true));
    let result = panic::catch_unwind(AssertUnwindSafe(f));
    IN_CELL.with(|c| c.set(false));
    result.unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".to_string());
        Observed::Panicked(message)
    })
}

/// The time a guarded cell may take.
pub const TIME_LIMIT: Duration = Duration::from_secs(5);

/// [`observe`] on a thread of its own; not returning within `limit` is
/// reported as a failure (the thread is left running: the test fails
/// anyway).
pub fn observe_with_time_limit(
    f: Arc<dyn Fn() -> Observed + Send + Sync>,
    limit: Duration,
) -> Observed {
    let (send, receive) = mpsc::channel();
    thread::spawn(move || {
        let _ = send.send(observe(&*f));
    });
    receive.recv_timeout(limit).unwrap_or_else(|_| {
        Observed::Panicked(format!("did not return within {:?} (a hang)", limit))
    })
}

/// A cell's result.
pub struct Outcome {
    pub column: String,
    pub row: Row,
    pub code: String,
    pub failure: Option<String>,
}

/// Runs every cell and judges it.
pub fn run_table(table: &Table, debug: bool) -> Vec<Outcome> {
    table
        .cells
        .iter()
        .map(|cell| {
            let observed = match cell.guarded {
                Some(limit) => observe_with_time_limit(cell.run.clone(), limit),
                None => observe(&*cell.run),
            };
            Outcome {
                column: cell.column.clone(),
                row: cell.row,
                code: code(&cell.expect),
                failure: judge(&cell.expect, &observed, debug).err(),
            }
        })
        .collect()
}

fn check_code(c: &Check) -> (u8, &'static str) {
    // (priority, code): a cell shows its most severe output.
    match c {
        Check::Nan => (9, "NaN"),
        Check::NonFinite => (8, "nf"),
        Check::NegInf => (7, "-inf"),
        Check::PosInf => (7, "inf"),
        Check::NoSample => (6, "none"),
        Check::SampleOrNone => (5, "s|n"),
        Check::UOrNone => (5, "u|n"),
        Check::Any => (4, "?"),
        Check::InRange(..) => (3, "rng"),
        Check::Finite => (2, "fin"),
        Check::Sample => (1, "smp"),
        Check::Approx(_)
        | Check::Exact(_)
        | Check::Bits(_)
        | Check::VecApprox(_)
        | Check::Length(_)
        | Check::Flag(_)
        | Check::U(_) => (0, "="),
    }
}

/// The short code of an expected outcome, for the summary.
pub fn code(expect: &Expect) -> String {
    match expect {
        Expect::Gives(checks) => checks
            .iter()
            .map(check_code)
            .max_by_key(|(p, _)| *p)
            .map_or("ok", |(_, c)| c)
            .to_string(),
        Expect::Fails(ErrKind::Mismatch { .. }) => "Elen".to_string(),
        Expect::Fails(ErrKind::EnergyGain) => "Egain".to_string(),
        Expect::Fails(ErrKind::Invalid { .. } | ErrKind::Names(_)) => "Err".to_string(),
        Expect::DebugAssert(inner) => format!("!{}", code(inner)),
        Expect::Panics => "PANIC".to_string(),
        Expect::Unspecified => "?".to_string(),
    }
}

/// The printed matrix: one line per column of the table (function and
/// argument), one field per row (input kind), transposed so that it fits a
/// terminal; failed cells are marked `✗`.
pub fn summary(table: &Table, outcomes: &[Outcome]) -> String {
    let width = table
        .columns
        .iter()
        .map(|c| c.chars().count())
        .max()
        .unwrap_or(0);
    let mut s = String::new();
    let _ = write!(s, "{:width$} ", "");
    for row in Row::ALL {
        let _ = write!(s, "{:>6}", row.label());
    }
    s.push('\n');
    for column in &table.columns {
        let _ = write!(s, "{column:width$} ");
        for row in Row::ALL {
            let field = outcomes
                .iter()
                .find(|o| &o.column == column && o.row == row)
                .map_or_else(
                    || "·".to_string(),
                    |o| {
                        if o.failure.is_some() {
                            format!("{}✗", o.code)
                        } else {
                            o.code.clone()
                        }
                    },
                );
            let _ = write!(s, "{field:>6}");
        }
        s.push('\n');
    }
    s
}

pub const LEGEND: &str = "\
codes: =  a defined value (closed form, or the clamp's value) · NaN  NaN propagated
       inf/-inf  ±∞ · nf  NaN or ±∞ · fin  finite · rng  in a documented range
       Err  InvalidParameter naming the argument · Egain  EnergyGain · Elen  LengthMismatch
       (outputs untouched) · none  no sample · smp  a valid sample · s|n  a valid sample or
       none · u|n  a point of [0,1)² or none · ok  Ok, nothing to check · ?  unspecified, no
       panic · PANIC  documented panic · !x  debug assertion (debug builds), x in release
       · ·  not applicable · ✗  the cell failed";

// ---------------------------------------------------------------------------
// Helpers for the calls
// ---------------------------------------------------------------------------

/// The scalars as outputs.
pub fn scalars(xs: impl IntoIterator<Item = f64>) -> Observed {
    Observed::Gave(xs.into_iter().map(Item::S).collect())
}

/// `Ok(items)` or the error (with nothing written, there being no output).
pub fn result<T>(r: Result<T, Error>, f: impl FnOnce(T) -> Vec<Item>) -> Observed {
    match r {
        Ok(v) => Observed::Gave(f(v)),
        Err(error) => Observed::Failed {
            error,
            untouched: true,
        },
    }
}

/// A buffer of `len` sentinels.
pub fn sentinels<T: TestReal>(len: usize) -> Vec<T> {
    vec![T::sentinel(); len]
}

/// `true` if every element still holds the sentinel.
pub fn untouched<T: TestReal>(out: &[T]) -> bool {
    out.iter().all(|x| x.bits() == T::sentinel().bits())
}

/// The batch's outputs after `result`: the values, or the error with
/// whether the outputs kept their sentinels.
pub fn batch_result<T: TestReal>(r: Result<(), Error>, outputs: &[&[T]]) -> Observed {
    match r {
        Ok(()) => {
            // Outputs one after the other: all of the first, then the second.
            scalars(outputs.iter().flat_map(|o| o.iter().map(|x| x.to_f64())))
        }
        Err(error) => Observed::Failed {
            error,
            untouched: outputs.iter().all(|o| untouched(o)),
        },
    }
}

// ---------------------------------------------------------------------------
// The documented formulas, in f64 with T-rounded intermediates
// ---------------------------------------------------------------------------

/// `max(x, 0)` with NaN kept (the crate's `max0`).
pub fn max0(x: f64) -> f64 {
    if x.is_nan() || x > 0.0 {
        x
    } else {
        0.0
    }
}

pub fn dot<T: Real>(a: V3, b: V3) -> f64 {
    r::<T>(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
}

pub fn add<T: Real>(a: V3, b: V3) -> V3 {
    [
        r::<T>(a[0] + b[0]),
        r::<T>(a[1] + b[1]),
        r::<T>(a[2] + b[2]),
    ]
}

pub fn sub<T: Real>(a: V3, b: V3) -> V3 {
    [
        r::<T>(a[0] - b[0]),
        r::<T>(a[1] - b[1]),
        r::<T>(a[2] - b[2]),
    ]
}

pub fn mul<T: Real>(a: V3, s: f64) -> V3 {
    [r::<T>(a[0] * s), r::<T>(a[1] * s), r::<T>(a[2] * s)]
}

/// `v·(1/|v|)` as documented for `normalize_or_nan` and the wide
/// `normalize`: NaN components for a zero or non-finite vector.
pub fn normalize<T: Real>(v: V3) -> V3 {
    let len = r::<T>(dot::<T>(v, v).sqrt());
    mul::<T>(v, r::<T>(1.0 / len))
}

/// The documented `R = 2(N·L)N − L`.
pub fn reflect_ref<T: Real>(l: V3, n: V3) -> V3 {
    let d = dot::<T>(n, l);
    sub::<T>(mul::<T>(n, r::<T>(d + d)), l)
}

/// The cosines every model is documented to be a function of.
#[derive(Clone, Copy, Debug)]
pub struct Cos {
    pub nl: f64,
    pub nv: f64,
    pub lv: f64,
    /// `N·(L+V)`.
    pub nh_sum: f64,
    /// `|L+V|²`.
    pub h2: f64,
}

/// From vectors: `N·(L+V)` and `|L+V|²` from the vector `L + V`.
pub fn cos_vectors<T: Real>(n: V3, l: V3, v: V3) -> Cos {
    let h = add::<T>(l, v);
    Cos {
        nl: dot::<T>(n, l),
        nv: dot::<T>(n, v),
        lv: dot::<T>(l, v),
        nh_sum: dot::<T>(n, h),
        h2: dot::<T>(h, h),
    }
}

/// From the three cosines, with the identities `N·L + N·V` and `2 + 2 L·V`.
pub fn cos_dots<T: Real>(nl: f64, nv: f64, lv: f64) -> Cos {
    Cos {
        nl,
        nv,
        lv,
        nh_sum: r::<T>(nl + nv),
        h2: r::<T>(2.0 + r::<T>(lv + lv)),
    }
}

thread_local! {
    /// Whether [`r_dot_v`] fuses its product and subtraction (see [`allowed`]).
    static FUSED: StdCell<bool> = const { StdCell::new(false) };
}

/// `R·V = 2(N·L)(N·V) − L·V`, as the Phong docs say it is computed; the
/// product and the subtraction "may fuse", which matters where the product
/// overflows and the difference does not.
pub fn r_dot_v<T: Real>(c: &Cos) -> f64 {
    let two_nl = r::<T>(c.nl + c.nl);
    if FUSED.with(StdCell::get) {
        r::<T>(two_nl * c.nv - c.lv)
    } else {
        r::<T>(r::<T>(two_nl * c.nv) - c.lv)
    }
}

/// The check of one output whose reference is `a` unfused and `b` fused:
/// their class if they agree, "non-finite" if both are, else anything.
pub fn either(a: f64, b: f64) -> Check {
    match (classify(a), classify(b)) {
        (Check::Approx(x), Check::Approx(_)) => Check::Approx(x),
        (x, y) if x == y => x,
        _ if !a.is_finite() && !b.is_finite() => Check::NonFinite,
        _ => Check::Any,
    }
}

/// The checks of a reference `f` evaluated with `R·V` unfused and fused:
/// what both evaluations allow, output by output.
pub fn allowed(f: impl Fn() -> Vec<f64>) -> Vec<Check> {
    FUSED.with(|c| c.set(false));
    let a = f();
    FUSED.with(|c| c.set(true));
    let b = f();
    FUSED.with(|c| c.set(false));
    a.iter().zip(&b).map(|(&x, &y)| either(x, y)).collect()
}

/// [`allowed`] as the outcome.
pub fn allowed_all(f: impl Fn() -> Vec<f64>) -> Expect {
    Expect::Gives(allowed(f))
}

/// `N·H = N·(L+V)/|L+V|`, 0 where `L + V = 0` (no bisector).
pub fn n_dot_h<T: Real>(c: &Cos) -> f64 {
    if c.h2 <= 0.0 {
        0.0
    } else {
        r::<T>(c.nh_sum / r::<T>(c.h2.sqrt()))
    }
}

/// Blinn-Phong's lobe base `N·(L+V)·max(N·(L+V), 0)/|L+V|²` (`(N·H)⁺²`,
/// which the intensity model raises to `α/2`; the product keeps a NaN or
/// `−∞` sum visible), 0 where `L + V = 0`.
///
/// Under [`with_fast_quotient`], the fast tier's form: `|L+V|²` has
/// `MIN_POSITIVE` added (the kernel's seed, which keeps the divisor normal),
/// and, with `estimate` (AVX-512's `f32` reciprocal estimate and Newton
/// step, `Lane::div_fast`), NaN where `|L+V|²` is `+∞` or the quotient is
/// not finite.
pub fn n_dot_h_squared<T: Real>(c: &Cos) -> f64 {
    let (fast, estimate) = FAST_QUOTIENT.with(StdCell::get);
    let h2 = if fast {
        r::<T>(c.h2 + T::MIN_POSITIVE.to_f64())
    } else {
        c.h2
    };
    if h2 <= 0.0 {
        return 0.0;
    }
    let quotient = r::<T>(r::<T>(c.nh_sum * max0(c.nh_sum)) / h2);
    if estimate && !h2.is_nan() && (h2.is_infinite() || quotient.is_infinite()) {
        f64::NAN
    } else {
        quotient
    }
}

thread_local! {
    /// `(fast tier, reciprocal estimate)` for [`n_dot_h_squared`].
    static FAST_QUOTIENT: StdCell<(bool, bool)> = const { StdCell::new((false, false)) };
}

/// Runs `f` with [`n_dot_h_squared`] in the fast tier's form (`fast`), with
/// AVX-512's reciprocal estimate (`estimate`) or the division.
pub fn with_fast_quotient<R>(fast: bool, estimate: bool, f: impl FnOnce() -> R) -> R {
    FAST_QUOTIENT.with(|c| c.set((fast, estimate)));
    let r = f();
    FAST_QUOTIENT.with(|c| c.set((false, false)));
    r
}

/// `x^α` of the lobe for `x = max(cos, 0)`: NaN for a NaN `x`, and for an
/// infinite one at `α = 0` (documented: such a cosine shows through
/// `x⁰ = 1`); else `x^α` (`+∞^α = +∞`), rounded.
pub fn lobe_pow<T: Real>(x: f64, alpha: f64) -> f64 {
    if x.is_nan() || (alpha == 0.0 && x.is_infinite()) {
        f64::NAN
    } else {
        r::<T>(x.powf(alpha))
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Lambert,
    Phong,
    BlinnPhong,
}

/// An intensity model's parameters.
#[derive(Clone, Copy, Debug)]
pub struct ModelSpec {
    pub kind: Kind,
    pub k_a: f64,
    pub k_d: f64,
    pub k_s: f64,
    pub alpha: f64,
}

/// A light: direction and powers `i_d`, `i_s`.
#[derive(Clone, Copy, Debug)]
pub struct RefLight {
    pub l: V3,
    pub i_d: f64,
    pub i_s: f64,
}

impl RefLight {
    pub fn unit(l: V3) -> Self {
        Self {
            l,
            i_d: 1.0,
            i_s: 1.0,
        }
    }
}

/// One light's `(diffuse, specular)`: `k_d·i_d·max(N·L, 0)` and
/// `k_s·i_s·max(c, 0)^α`, the latter 0 where `N·L ≤ 0`.
pub fn light_terms<T: Real>(m: &ModelSpec, c: &Cos, i_d: f64, i_s: f64) -> (f64, f64) {
    let diffuse = r::<T>(r::<T>(m.k_d * i_d) * max0(c.nl));
    let (lobe_cos, alpha) = match m.kind {
        Kind::Lambert => return (diffuse, 0.0),
        Kind::Phong => (r_dot_v::<T>(c), m.alpha),
        Kind::BlinnPhong => (n_dot_h_squared::<T>(c), m.alpha / 2.0),
    };
    let specular = if c.nl <= 0.0 {
        0.0
    } else {
        r::<T>(r::<T>(m.k_s * i_s) * lobe_pow::<T>(max0(lobe_cos), alpha))
    };
    (diffuse, specular)
}

/// `[ambient, diffuse, specular]` summed over `lights`.
pub fn terms<T: Real>(m: &ModelSpec, ambient: f64, n: V3, v: V3, lights: &[RefLight]) -> [f64; 3] {
    let mut t = [r::<T>(m.k_a * ambient), 0.0, 0.0];
    for light in lights {
        let (d, s) = light_terms::<T>(m, &cos_vectors::<T>(n, light.l, v), light.i_d, light.i_s);
        t[1] = r::<T>(t[1] + d);
        t[2] = r::<T>(t[2] + s);
    }
    t
}

/// `ambient + diffuse + specular`.
pub fn total<T: Real>(t: [f64; 3]) -> f64 {
    r::<T>(r::<T>(t[0] + t[1]) + t[2])
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BrdfKind {
    Lambert,
    Phong,
    BlinnExact,
    BlinnPopular,
}

/// A BRDF's (validated) parameters.
#[derive(Clone, Copy, Debug)]
pub struct BrdfSpec {
    pub kind: BrdfKind,
    pub k_d: f64,
    pub k_s: f64,
    pub n: f64,
}

/// The documented normalization of the specular lobe.
pub fn lobe_norm(kind: BrdfKind, n: f64) -> f64 {
    use std::f64::consts::PI;
    match kind {
        BrdfKind::Lambert => 0.0,
        BrdfKind::Phong => (n + 2.0) / (2.0 * PI),
        BrdfKind::BlinnExact => (n + 2.0) * (n + 4.0) / (8.0 * PI * ((-n / 2.0).exp2() + n)),
        BrdfKind::BlinnPopular => (n + 8.0) / (8.0 * PI),
    }
}

/// `0` or NaN: a NaN or infinite cosine shows in a constant BRDF.
fn nan_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        0.0
    } else {
        f64::NAN
    }
}

/// `f(L, V)`: 0 unless `N·L > 0` and `N·V > 0` (a NaN cosine is not `≤ 0`).
pub fn brdf_ref<T: Real>(b: &BrdfSpec, c: &Cos) -> f64 {
    let diffuse = r::<T>(b.k_d * r::<T>(std::f64::consts::FRAC_1_PI));
    let norm = r::<T>(b.k_s * lobe_norm(b.kind, b.n));
    let value = match b.kind {
        BrdfKind::Lambert => diffuse + nan_or_zero(c.nl) + nan_or_zero(c.nv),
        BrdfKind::Phong => r::<T>(norm * lobe_pow::<T>(max0(r_dot_v::<T>(c)), b.n) + diffuse),
        BrdfKind::BlinnExact | BrdfKind::BlinnPopular => {
            r::<T>(norm * lobe_pow::<T>(max0(n_dot_h::<T>(c)), b.n) + diffuse)
        }
    };
    if c.nl <= 0.0 || c.nv <= 0.0 {
        0.0
    } else {
        value
    }
}

/// `f(L, V)·max(N·L, 0)`.
pub fn brdf_times_cos_ref<T: Real>(b: &BrdfSpec, c: &Cos) -> f64 {
    r::<T>(brdf_ref::<T>(b, c) * max0(c.nl))
}
