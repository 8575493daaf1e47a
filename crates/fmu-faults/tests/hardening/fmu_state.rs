//! FMU states from the outside: every truncation and every bit flip of a serialized state, headers
//! that are well sealed but wrong (format version, another model's state, machine state, times,
//! lengths), garbage in the model's part, and pointers that were freed or belong elsewhere. Each is
//! refused with fmi2Error and a message; nothing is handed out for refused bytes.
//!
//! The byte layout is the layer's (crates/fmi-slave/src/state.rs): magic (8), version (4), GUID
//! length (4) and GUID, machine state (1), four times (8 each), payload length (8) and payload,
//! CRC-32 (4).

use crate::common::*;
use fmi2_host::standard::State;
use fmi2_host::sys::*;
use fmi2_host::{Instance, ERROR, OK};

/// A serialized state of a shutter instance that has stepped a little.
fn serialized(target: Target) -> Vec<u8> {
    let fmu = in_state(target, State::StepComplete, "state-source");
    for k in 0..5 {
        expect(fmu.do_step(k as f64 * 1e-3, 1e-3), OK, &fmu, "step");
    }
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    expect(fmu.get_fmu_state(&mut state), OK, &fmu, "fmi2GetFMUstate");
    let bytes = fmu.serialize_fmu_state(state).expect("serializes");
    expect(fmu.free_fmu_state(&mut state), OK, &fmu, "fmi2FreeFMUstate");
    bytes
}

/// A frame whose body was edited, re-sealed with the layer's own CRC.
fn sealed(mut frame: Vec<u8>) -> Vec<u8> {
    fmi_slave::state::reseal(&mut frame);
    frame
}

/// DeSerialize into `fmu` (which is put back into Instantiated by fmi2Reset after a refusal);
/// returns the status and the message of a refusal.
fn try_deserialize(fmu: &Instance, bytes: &[u8]) -> (fmi2Status, String) {
    let mut slot: fmi2FMUstate = std::ptr::null_mut();
    let status = fmu.deserialize_fmu_state(bytes, &mut slot);
    if status == OK {
        assert!(!slot.is_null());
        expect(fmu.free_fmu_state(&mut slot), OK, fmu, "fmi2FreeFMUstate");
        return (OK, String::new());
    }
    assert!(slot.is_null(), "nothing is handed out for refused bytes");
    let message = fmu.last_message();
    expect(fmu.reset(), OK, fmu, "fmi2Reset after the refusal");
    (status, message)
}

#[test]
fn every_truncation_and_every_bit_flip_is_refused() {
    let bytes = serialized(shutter());
    let fmu = instantiate(shutter(), "state-mutations");
    assert_eq!(try_deserialize(&fmu, &bytes).0, OK, "the intact state is accepted (positive control)");
    let mut cases = 0;
    for n in 0..bytes.len() {
        let (status, message) = try_deserialize(&fmu, &bytes[..n]);
        assert_eq!(status, ERROR, "a state cut to {n} of {} bytes", bytes.len());
        assert!(message.contains("fmi2DeSerializeFMUstate"), "{n}: {message}");
        cases += 1;
    }
    for bit in 0..bytes.len() * 8 {
        let mut flipped = bytes.clone();
        flipped[bit / 8] ^= 1 << (bit % 8);
        let (status, message) = try_deserialize(&fmu, &flipped);
        assert_eq!(status, ERROR, "bit {bit} flipped");
        assert!(message.contains("corrupt") || message.contains("magic"), "bit {bit}: {message}");
        cases += 1;
    }
    let mut extended = bytes.clone();
    extended.push(0);
    assert_eq!(try_deserialize(&fmu, &extended).0, ERROR, "a trailing byte");
    assert_eq!(cases, bytes.len() * 9);
    report("FMU state truncations and bit flips", cases);
}

#[test]
fn well_sealed_but_wrong_states_are_refused_by_what_is_wrong() {
    let bytes = serialized(shutter());
    let guid = shutter_fmi::shutter::guid();
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    assert_eq!(&bytes[16..16 + guid_len], guid.as_bytes(), "the layout above");
    let machine = 16 + guid_len;
    let times = machine + 1;
    let payload_len_at = times + 32;
    let edit = |at: usize, new: &[u8]| {
        let mut b = bytes.clone();
        b[at..at + new.len()].copy_from_slice(new);
        sealed(b)
    };
    let mut garbage_payload = bytes[..payload_len_at + 8].to_vec();
    garbage_payload.extend_from_slice(&vec![b'{'; bytes.len() - payload_len_at - 12]);
    garbage_payload.extend_from_slice(&[0; 4]);
    let pointing = serialized_pointing();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("format version 2", edit(8, &2u32.to_le_bytes()), "version 2"),
        ("GUID length beyond the end", edit(12, &u32::MAX.to_le_bytes()), "truncated"),
        ("machine state 6 (fatal)", edit(machine, &[6]), "machine state"),
        ("machine state 99", edit(machine, &[99]), "machine state"),
        ("time NaN", edit(times, &f64::NAN.to_le_bytes()), "non-finite"),
        ("last successful time +Inf", edit(times + 24, &f64::INFINITY.to_le_bytes()), "non-finite"),
        ("payload length beyond the end", edit(payload_len_at, &u64::MAX.to_le_bytes()), "truncated"),
        (
            "payload shorter than its length",
            edit(payload_len_at, &((bytes.len() - payload_len_at - 12) as u64 - 1).to_le_bytes()),
            "trailing",
        ),
        ("garbage payload", sealed(garbage_payload), "rejected by the model"),
        ("a TelescopePointing state", pointing, "belongs to the model"),
    ];
    let fmu = instantiate(shutter(), "state-headers");
    for (what, frame, word) in &cases {
        let (status, message) = try_deserialize(&fmu, frame);
        assert_eq!(status, ERROR, "{what}");
        assert!(message.contains(word), "{what}: '{word}' not in: {message}");
    }
    // Positive control: re-sealing the intact body changes nothing.
    assert_eq!(sealed(bytes.clone()), bytes);
    assert_eq!(try_deserialize(&fmu, &bytes).0, OK);
}

fn serialized_pointing() -> Vec<u8> {
    let fmu = instantiate(pointing(), "pointing-state");
    expect(fmu.setup_experiment(None, 0.0, None), OK, &fmu, "setup");
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    expect(fmu.get_fmu_state(&mut state), OK, &fmu, "fmi2GetFMUstate");
    let bytes = fmu.serialize_fmu_state(state).expect("serializes");
    expect(fmu.free_fmu_state(&mut state), OK, &fmu, "fmi2FreeFMUstate");
    bytes
}

#[test]
fn freed_foreign_and_made_up_state_pointers_are_refused() {
    let a = in_state(shutter(), State::StepComplete, "state-owner");
    let b = in_state(shutter(), State::StepComplete, "state-other");
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    expect(a.get_fmu_state(&mut state), OK, &a, "fmi2GetFMUstate");
    let theirs = state;

    // Another instance's state: refused by every function that takes one, and still A's.
    let raw = b.lib().raw();
    let mut size = 0usize;
    let mut slot = theirs;
    let answers = unsafe {
        [
            raw.fmi2SetFMUstate(b.component(), theirs),
            raw.fmi2SerializedFMUstateSize(b.component(), theirs, &mut size),
            raw.fmi2FreeFMUstate(b.component(), &mut slot),
        ]
    };
    assert_eq!(answers, [ERROR; 3], "B refuses A's state: {:?}", b.messages());
    assert!(b.last_message().contains("not created by this instance"), "{}", b.last_message());
    assert_eq!(slot, theirs, "a refused free leaves the pointer alone");
    expect(a.set_fmu_state(theirs), OK, &a, "A's state still works in A");

    // fmi2GetFMUstate with *FMUstate set to a pointer that is not one of this instance's.
    let c = in_state(shutter(), State::StepComplete, "state-update-foreign");
    let mut foreign = theirs;
    expect(c.get_fmu_state(&mut foreign), ERROR, &c, "fmi2GetFMUstate updating A's state");
    assert_eq!(foreign, theirs);

    // A made-up pointer value: checked against the instance's own states before any use.
    let d = in_state(shutter(), State::StepComplete, "state-made-up");
    expect(d.set_fmu_state(0x1000 as fmi2FMUstate), ERROR, &d, "fmi2SetFMUstate(0x1000)");

    // Freed twice: the second free (of a copy of the pointer) is refused, not a double free.
    let copy = state;
    expect(a.free_fmu_state(&mut state), OK, &a, "fmi2FreeFMUstate");
    assert!(state.is_null(), "fmi2FreeFMUstate sets the pointer to NULL");
    let mut again = copy;
    expect(a.free_fmu_state(&mut again), ERROR, &a, "fmi2FreeFMUstate a second time");
    assert!(a.last_message().contains("already freed"), "{}", a.last_message());
    // Freeing NULL is a no-op (FMI 2.0: "If *FMUstate is NULL, the call is ignored").
    let e = in_state(shutter(), State::StepComplete, "state-free-null");
    let mut null: fmi2FMUstate = std::ptr::null_mut();
    expect(e.free_fmu_state(&mut null), OK, &e, "fmi2FreeFMUstate(NULL)");
}

#[test]
fn a_state_taken_while_parameters_are_being_edited_restores() {
    // Found by the fuzzer: between two fmi2SetReal calls the relations between parameters may not
    // hold yet (a ball larger than the pitch circle), and a state taken then must still restore.
    let fmu = instantiate(shutter(), "state-mid-edit");
    expect(fmu.set_real(&[vr("bearing.pitch_diameter")], &[1e-3]), OK, &fmu, "a pitch circle smaller than the ball");
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    expect(fmu.get_fmu_state(&mut state), OK, &fmu, "fmi2GetFMUstate");
    expect(fmu.set_fmu_state(state), OK, &fmu, "fmi2SetFMUstate of its own state");
    let bytes = fmu.serialize_fmu_state(state).expect("serializes");
    let fresh = instantiate(shutter(), "state-mid-edit-copy");
    assert_eq!(try_deserialize(&fresh, &bytes).0, OK, "and in another instance: {:?}", fresh.messages());
    // The relations are still enforced where they matter: at the end of initialisation.
    expect(fmu.setup_experiment(None, 0.0, None), OK, &fmu, "setup");
    expect(fmu.enter_initialization_mode(), OK, &fmu, "enter");
    expect(fmu.exit_initialization_mode(), ERROR, &fmu, "exit with a ball larger than its pitch circle");
    assert!(fmu.last_message().contains("bearing.pitch_diameter"), "{}", fmu.last_message());
    expect(fmu.free_fmu_state(&mut state), OK, &fmu, "fmi2FreeFMUstate (allowed in the error state)");
}

/// `bytes` with one occurrence of `from` in the model's JSON payload replaced by `to` (same length),
/// re-sealed.
fn with_payload_edit(bytes: &[u8], from: &str, to: &str) -> Vec<u8> {
    assert_eq!(from.len(), to.len(), "a same-length edit keeps the frame's lengths");
    let at = bytes.windows(from.len()).position(|w| w == from.as_bytes()).unwrap_or_else(|| panic!("'{from}' in the payload"));
    let mut edited = bytes.to_vec();
    edited[at..at + to.len()].copy_from_slice(to.as_bytes());
    sealed(edited)
}

#[test]
fn a_forged_payload_is_held_to_what_fmi2_set_would_accept() {
    // Found by the fuzzer: a state whose JSON said drive.source = 4 or omega = 1000 rad/s was
    // restored, and the instance then reported values outside their declared ranges.
    let bytes = serialized(shutter());
    let fmu = instantiate(shutter(), "state-forged");
    for (from, to, word) in [("\"source\":1", "\"source\":4", "drive.source"), ("\"omega\":0.0", "\"omega\":1e3", "omega")] {
        let (status, message) = try_deserialize(&fmu, &with_payload_edit(&bytes, from, to));
        assert_eq!(status, ERROR, "{to}");
        assert!(message.contains(word) && message.contains("allowed"), "{to}: {message}");
    }
}

#[test]
fn a_state_whose_layer_time_runs_ahead_of_the_model_cannot_make_a_step_integrate_the_gap() {
    // Found while fuzzing: a frame claiming t = 10⁴ s around a model at 5 ms restored, and the next
    // step of 1 ms then integrated 10⁴ s. The step is now refused, with the two times.
    let bytes = serialized(shutter());
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let time_at = 16 + guid_len + 1;
    let mut forged = bytes.clone();
    forged[time_at..time_at + 8].copy_from_slice(&1e4f64.to_le_bytes());
    let forged = sealed(forged);
    let fmu = instantiate(shutter(), "state-time-ahead");
    let mut slot: fmi2FMUstate = std::ptr::null_mut();
    expect(fmu.deserialize_fmu_state(&forged, &mut slot), OK, &fmu, "the frame itself is well formed");
    expect(fmu.set_fmu_state(slot), OK, &fmu, "fmi2SetFMUstate");
    expect(fmu.do_step(1e4, 1e-3), ERROR, &fmu, "the step after it");
    assert!(fmu.last_message().contains("inconsistent"), "{}", fmu.last_message());
}
