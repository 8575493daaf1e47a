//! Reading a fuzz input: a cursor over the bytes that reads zeros once they run out (so every byte
//! string is a valid input and a truncated one still means something), and the tables of
//! interesting arguments the bytes choose from.

use fmi_slave::{Variable, VariableType};

pub struct Input<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Input<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Input { data, at: 0 }
    }

    pub fn is_empty(&self) -> bool {
        self.at >= self.data.len()
    }

    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at = (self.at + 1).min(self.data.len());
        b
    }

    pub fn bool(&mut self) -> bool {
        self.u8() & 1 == 1
    }

    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    pub fn f64(&mut self) -> f64 {
        let mut b = [0u8; 8];
        b.iter_mut().for_each(|x| *x = self.u8());
        f64::from_le_bytes(b)
    }

    /// One of `items` (which must not be empty).
    pub fn choose<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.u8() as usize % items.len()]
    }

    /// Up to `n` of the next bytes (fewer at the end of the input).
    pub fn take(&mut self, n: usize) -> &'a [u8] {
        let end = self.at.saturating_add(n).min(self.data.len());
        let slice = &self.data[self.at..end];
        self.at = end;
        slice
    }

    /// Everything not read yet.
    pub fn rest(&mut self) -> &'a [u8] {
        self.take(usize::MAX)
    }
}

/// Reals that break careless code: signed zeros, NaN, infinities, the smallest subnormal and
/// normal numbers, the largest finite ones.
pub const SPECIAL_REALS: [f64; 16] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    f64::MAX,
    f64::MIN,
    1e300,
    -1e300,
    1e-300,
    0.5,
];

/// A value just outside `x`: far enough not to round back onto it.
fn beyond(x: f64, up: bool) -> f64 {
    let delta = (x.abs() * 1e-9).max(1e-12);
    if up {
        x + delta
    } else {
        x - delta
    }
}

/// A Real for `variable`: special values, its bounds, just inside and just outside them, its start
/// value, a value between its bounds, or any bit pattern.
pub fn real_for(variable: &Variable, input: &mut Input) -> f64 {
    let (min, max, start) = match variable.var_type {
        VariableType::Real { min, max, start, .. } => (min, max, start),
        VariableType::Integer { min, max, start, .. } => (min.map(f64::from), max.map(f64::from), start.map(f64::from)),
        VariableType::Boolean { .. } => (Some(0.0), Some(1.0), None),
    };
    let lo = min.unwrap_or(f64::MIN);
    let hi = max.unwrap_or(f64::MAX);
    match input.u8() % 16 {
        0 | 1 => input.choose(&SPECIAL_REALS),
        2 => lo,
        3 => hi,
        4 => beyond(lo, false),
        5 => beyond(hi, true),
        6 => lo.next_up(),
        7 => hi.next_down(),
        8 | 9 => start.unwrap_or(0.0),
        10..=12 => {
            // Written so that it cannot overflow for unbounded variables.
            let f = input.u8() as f64 / 255.0;
            lo * (1.0 - f) + hi * f
        }
        13 => start.map_or(1.0, |s| s * 2.0),
        _ => input.f64(),
    }
}

/// An Integer for `variable`: its bounds and their neighbours, its start value, the extremes of
/// the type, or any bit pattern.
pub fn integer_for(variable: &Variable, input: &mut Input) -> i32 {
    let (min, max, start) = match variable.var_type {
        VariableType::Integer { min, max, start, .. } => (min, max, start),
        _ => (None, None, None),
    };
    let lo = min.unwrap_or(i32::MIN);
    let hi = max.unwrap_or(i32::MAX);
    match input.u8() % 12 {
        0 => lo,
        1 => hi,
        2 => lo.wrapping_sub(1),
        3 => hi.wrapping_add(1),
        4..=6 => start.unwrap_or(0),
        7 => lo.saturating_add((input.u8() as i32) % (hi.saturating_sub(lo).saturating_add(1)).max(1)),
        8 => input.choose(&[0, 1, -1, 2]),
        9 => input.choose(&[i32::MIN, i32::MAX]),
        _ => input.u32() as i32,
    }
}

/// An fmi2Boolean: the two legal values and illegal ones.
pub fn boolean(input: &mut Input) -> i32 {
    input.choose(&[0, 1, 0, 1, 2, -1, i32::MIN])
}

/// Times for fmi2SetupExperiment: ordinary, negative, huge, tiny, not finite, any.
pub fn time(input: &mut Input) -> f64 {
    match input.u8() % 12 {
        0..=3 => 0.0,
        4 => 1.5,
        5 => -2.0,
        6 => 1e9,
        7 | 8 => input.choose(&SPECIAL_REALS),
        _ => input.f64(),
    }
}

/// Communication step sizes: usual ones, zero, negative, subnormal, huge, not finite, any.
pub fn step_size(input: &mut Input) -> f64 {
    match input.u8() % 16 {
        0..=3 => 1e-3,
        4 => 1e-4,
        5 => 1e-2,
        6 => 1e-6,
        7 => 0.0,
        8 => -0.0,
        9 => -1e-3,
        10 => 5e-324,
        11 => f64::MIN_POSITIVE,
        12 => 1e300,
        13 => input.choose(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, f64::MAX]),
        _ => input.f64(),
    }
}
