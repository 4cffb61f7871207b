//! The bytes a pickled `RunResult` carries: its summary and the log's names as TOML
//! (which keeps infinities, as a `realtime_factor` can be), then each column of the log as
//! little-endian numbers. Unpickling gives back every value bit for bit, at the speed of a
//! copy (a TOML or JSON log would take longer to read than the run took to compute).

use aeromanip_core::sim::{AllocationCode, RunResult, RunSummary, SimLog};
use serde::{Deserialize, Serialize};

/// First bytes of the state, with its version.
const MAGIC: &[u8; 8] = b"amrun\x00\x00\x03";

/// The version before the drag's column: read with the drag zero (no run before it had
/// any).
const MAGIC_V2: &[u8; 8] = b"amrun\x00\x00\x02";

/// What is not a column.
#[derive(Serialize, Deserialize)]
struct Header {
    summary: RunSummary,
    joint_names: Vec<String>,
    rotor_count: usize,
    step_ns: u64,
}

/// `result` as bytes for [`decode`].
pub fn encode(result: &RunResult) -> Result<Vec<u8>, String> {
    let log = &result.log;
    let header = Header {
        summary: result.summary.clone(),
        joint_names: log.joint_names.clone(),
        rotor_count: log.rotor_count,
        step_ns: log.step_ns,
    };
    let header = toml::to_string(&header).map_err(|e| format!("the summary: {e}"))?;
    let mut out = Writer(MAGIC.to_vec());
    out.bytes(header.as_bytes());
    out.words(log.step.iter().copied());
    out.floats(&log.time_s);
    for rows in [&log.position_m, &log.velocity_m_s, &log.attitude_rad] {
        out.floats(rows.as_flattened());
    }
    out.floats(log.angular_velocity_rad_s.as_flattened());
    out.floats(log.quaternion_xyzw.as_flattened());
    for columns in [
        &log.joint_position_rad,
        &log.joint_velocity_rad_s,
        &log.joint_torque_n_m,
        &log.rotor_speed_rad_s,
        &log.rotor_thrust_n,
    ] {
        out.floats(columns);
    }
    out.floats(log.reaction_force_n.as_flattened());
    out.floats(log.reaction_torque_n_m.as_flattened());
    out.floats(log.external_force_n.as_flattened());
    out.floats(log.external_torque_n_m.as_flattened());
    out.floats(log.drag_force_n.as_flattened());
    out.floats(log.control_u.as_flattened());
    out.bytes(
        &log.allocation_status
            .iter()
            .map(|&c| c as u8)
            .collect::<Vec<_>>(),
    );
    out.words(log.saturated_rotors.iter().map(|&n| u64::from(n)));
    Ok(out.0)
}

/// The run [`encode`] wrote; an error says what does not fit (bytes cut short, or not
/// these bytes at all), never a panic.
pub fn decode(bytes: &[u8]) -> Result<RunResult, String> {
    let mut r = Reader(bytes);
    let magic = r.take(MAGIC.len())?;
    if magic != MAGIC && magic != MAGIC_V2 {
        return Err("not the state of a pickled RunResult of this version".into());
    }
    let header = std::str::from_utf8(r.bytes()?).map_err(|e| e.to_string())?;
    let header: Header = toml::from_str(header).map_err(|e| e.to_string())?;
    // In the order `encode` wrote them; every field named, so that a new column of the
    // log cannot be forgotten here.
    let (step, time_s) = (r.words()?, r.floats()?);
    let (position_m, velocity_m_s, attitude_rad) = (r.rows()?, r.rows()?, r.rows()?);
    let (angular_velocity_rad_s, quaternion_xyzw) = (r.rows()?, r.rows()?);
    let (joint_position_rad, joint_velocity_rad_s) = (r.floats()?, r.floats()?);
    let joint_torque_n_m = r.floats()?;
    let (rotor_speed_rad_s, rotor_thrust_n) = (r.floats()?, r.floats()?);
    let (reaction_force_n, reaction_torque_n_m) = (r.rows()?, r.rows()?);
    let (external_force_n, external_torque_n_m) = (r.rows()?, r.rows()?);
    let drag_force_n = match magic == MAGIC_V2 {
        true => vec![[0.0; 3]; step.len()],
        false => r.rows()?,
    };
    let control_u = r.rows()?;
    let allocation_status = (r.bytes()?.iter())
        .map(|&c| match c {
            0 => Ok(AllocationCode::Solved),
            1 => Ok(AllocationCode::Saturated),
            2 => Ok(AllocationCode::FellBack),
            other => Err(format!("allocation status code {other}")),
        })
        .collect::<Result<_, _>>()?;
    let saturated_rotors = (r.words()?.into_iter())
        .map(|n| u32::try_from(n).map_err(|_| format!("{n} saturated rotors")))
        .collect::<Result<_, _>>()?;
    let log = SimLog {
        joint_names: header.joint_names,
        rotor_count: header.rotor_count,
        step_ns: header.step_ns,
        step,
        time_s,
        position_m,
        velocity_m_s,
        attitude_rad,
        angular_velocity_rad_s,
        quaternion_xyzw,
        joint_position_rad,
        joint_velocity_rad_s,
        joint_torque_n_m,
        rotor_speed_rad_s,
        rotor_thrust_n,
        reaction_force_n,
        reaction_torque_n_m,
        external_force_n,
        external_torque_n_m,
        drag_force_n,
        control_u,
        allocation_status,
        saturated_rotors,
    };
    if !r.0.is_empty() {
        return Err(format!("{} bytes past the end", r.0.len()));
    }
    log.check_columns()?;
    Ok(RunResult {
        summary: header.summary,
        log,
    })
}

/// Length-prefixed little-endian columns.
struct Writer(Vec<u8>);

impl Writer {
    fn count(&mut self, n: usize) {
        self.0.extend_from_slice(&(n as u64).to_le_bytes());
    }

    fn bytes(&mut self, b: &[u8]) {
        self.count(b.len());
        self.0.extend_from_slice(b);
    }

    fn floats(&mut self, values: &[f64]) {
        self.count(values.len());
        for x in values {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }

    fn words(&mut self, values: impl ExactSizeIterator<Item = u64>) {
        self.count(values.len());
        for x in values {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }
}

/// Reads what [`Writer`] wrote, front to back.
struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if n > self.0.len() {
            return Err(format!(
                "cut short: {n} bytes wanted, {} left",
                self.0.len()
            ));
        }
        let (head, rest) = self.0.split_at(n);
        self.0 = rest;
        Ok(head)
    }

    fn count(&mut self) -> Result<usize, String> {
        let n = u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes"));
        usize::try_from(n).map_err(|_| format!("a count of {n}"))
    }

    fn bytes(&mut self) -> Result<&'a [u8], String> {
        let n = self.count()?;
        self.take(n)
    }

    fn eights(&mut self) -> Result<impl Iterator<Item = [u8; 8]> + 'a, String> {
        let n = self.count()?;
        let bytes = self.take(n.checked_mul(8).ok_or("a count past memory")?)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|c| c.try_into().expect("8 bytes")))
    }

    fn floats(&mut self) -> Result<Vec<f64>, String> {
        Ok(self.eights()?.map(f64::from_le_bytes).collect())
    }

    fn words(&mut self) -> Result<Vec<u64>, String> {
        Ok(self.eights()?.map(u64::from_le_bytes).collect())
    }

    fn rows<const N: usize>(&mut self) -> Result<Vec<[f64; N]>, String> {
        let flat = self.floats()?;
        if flat.len() % N != 0 {
            return Err(format!("{} values are not rows of {N}", flat.len()));
        }
        Ok(flat
            .chunks_exact(N)
            .map(|c| c.try_into().expect("N values"))
            .collect())
    }
}
