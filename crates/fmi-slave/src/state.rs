//! Byte format of an FMU state, the same in memory (fmi2GetFMUstate) and serialized:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `FMI2SLV\0` |
//! | 4 | format version (little endian) |
//! | 4 + n | GUID length and UTF-8 bytes: a state only restores into the model it came from |
//! | 1 + 8·4 | layer state: machine state, time, start time, stop time (NaN: none), last successful time |
//! | 8 + m | model payload length and bytes |
//! | 4 | CRC-32 of everything before |

const MAGIC: &[u8; 8] = b"FMI2SLV\0";
const VERSION: u32 = 1;

/// What the layer itself keeps in a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerState {
    pub fsm_state: u8,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
}

pub fn encode(guid: &str, layer: &LayerState, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(64 + guid.len() + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    out.extend_from_slice(guid.as_bytes());
    out.push(layer.fsm_state);
    for v in [layer.time, layer.start_time, layer.stop_time.unwrap_or(f64::NAN), layer.last_successful_time] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    out.extend_from_slice(&[0; 4]);
    reseal(&mut out);
    out
}

/// Writes the trailing CRC-32 of a frame over everything before it (frames shorter than the CRC
/// are left alone). Tests and fuzzers that edit a frame's body use it to get past the checksum.
pub fn reseal(frame: &mut [u8]) {
    if let Some(body) = frame.len().checked_sub(4) {
        let crc = crc32fast::hash(&frame[..body]);
        frame[body..].copy_from_slice(&crc.to_le_bytes());
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|e| *e <= self.bytes.len()).ok_or_else(|| {
            format!("FMU state truncated: {what} needs {n} bytes at offset {}, the state has {}", self.at, self.bytes.len())
        })?;
        let slice = &self.bytes[self.at..end];
        self.at = end;
        Ok(slice)
    }

    fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().expect("4 bytes")))
    }

    fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().expect("8 bytes")))
    }

    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64(what)?))
    }
}

/// Checks a state's framing and origin; returns the layer state and the model's payload.
pub fn decode<'a>(guid: &str, bytes: &'a [u8]) -> Result<(LayerState, &'a [u8]), String> {
    if bytes.len() < MAGIC.len() + 8 || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not an FMU state of this slave (bad magic)".into());
    }
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    let stored = u32::from_le_bytes(crc.try_into().expect("4 bytes"));
    if crc32fast::hash(body) != stored {
        return Err("FMU state corrupted: checksum mismatch".into());
    }
    let mut r = Reader { bytes: body, at: MAGIC.len() };
    let version = r.u32("the format version")?;
    if version != VERSION {
        return Err(format!("FMU state format version {version} is not supported (this binary reads {VERSION})"));
    }
    let n = r.u32("the GUID length")? as usize;
    let origin = r.take(n, "the GUID")?;
    if origin != guid.as_bytes() {
        return Err(format!("FMU state belongs to the model with GUID {}, not {guid}", String::from_utf8_lossy(origin)));
    }
    let fsm_state = r.take(1, "the machine state")?[0];
    let time = r.f64("the time")?;
    let start_time = r.f64("the start time")?;
    let stop = r.f64("the stop time")?;
    let last_successful_time = r.f64("the last successful time")?;
    let m = r.u64("the payload length")? as usize;
    let payload = r.take(m, "the model payload")?;
    if r.at != body.len() {
        return Err(format!("FMU state has {} unexpected trailing bytes", body.len() - r.at));
    }
    if !(time.is_finite() && start_time.is_finite() && last_successful_time.is_finite()) {
        return Err("FMU state holds non-finite times".into());
    }
    let stop_time = if stop.is_nan() { None } else { Some(stop) };
    Ok((LayerState { fsm_state, time, start_time, stop_time, last_successful_time }, payload))
}
