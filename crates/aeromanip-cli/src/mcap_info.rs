//! `inspect run.mcap`: what a log holds — the run it records (its `aeromanip.run` and
//! `aeromanip.summary` metadata, see [`crate::mcap_log`]), its time span, and each
//! channel's topic, schema and message count. Read from the summary section; a log
//! without one (a file cut short) is read message by message, up to where it breaks.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use mcap::records::Metadata;
use mcap::Summary;

/// The bytes that open and end an MCAP file.
const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// One channel of a log: topic, schema name, message encoding and message count.
struct ChannelInfo {
    topic: String,
    schema: String,
    encoding: String,
    messages: u64,
}

/// What the text reports of a log.
struct LogInfo {
    channels: BTreeMap<u16, ChannelInfo>,
    messages: u64,
    /// First and last log time (ns), when there are messages.
    span_ns: Option<(u64, u64)>,
    metadata: Vec<Metadata>,
    /// Metadata records the summary indexes but that cannot be read.
    unreadable_metadata: usize,
    /// Why the messages stop early (no summary section, and the data is cut or damaged).
    broken: Option<String>,
}

/// The scenario a log ran, made again from its record, and what may make the run differ.
pub struct LoggedScenario {
    /// The scenario, its user's files read from the log's copies.
    pub scenario: aeromanip_core::sim::Scenario,
    /// Why the run made again may differ from the logged one: another version of
    /// aeromanip wrote the log, or one that kept no copies of the user's files (they are
    /// read from disk as they are now). See also [`changed_copy_notes`].
    pub notes: Vec<String>,
}

/// For a scenario made again from a log (after any overrides): each of the user's files
/// it read from the log's copy that differs on disk now, which the run does not read.
pub fn changed_copy_notes(scenario: &aeromanip_core::sim::Scenario) -> Vec<String> {
    (scenario.files_read_from_record())
        .filter(|(path, text)| std::fs::read_to_string(path).is_ok_and(|now| now != *text))
        .map(|(path, _)| {
            format!(
                "'{}' has changed since the log was written: the run reads the log's copy of it",
                path.display()
            )
        })
        .collect()
}

/// The scenario the MCAP log at `name` ran, when `name` is a file ending in `.mcap`
/// (`aeromanip run LOG.mcap`, Python's `load_scenario("LOG.mcap")`); `None` otherwise.
pub fn logged_scenario(name: &str) -> Option<Result<LoggedScenario, String>> {
    let path = std::path::Path::new(name);
    let is_log = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    if !is_log || !path.is_file() {
        return None;
    }
    let loaded = std::fs::read(path)
        .map_err(|e| format!("cannot read '{name}': {e}"))
        .and_then(|bytes| logged_scenario_of(name, &bytes));
    Some(loaded)
}

/// Whether `bytes` start as an MCAP file does (a log, perhaps cut short).
pub fn is_mcap(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

/// The scenario the MCAP log `bytes`, named `name` in messages, ran (see
/// [`logged_scenario`]): for a log that is no file (on standard input).
pub fn logged_scenario_of(name: &str, bytes: &[u8]) -> Result<LoggedScenario, String> {
    scenario_record(name, bytes).and_then(|record| {
        let source = format!("{name} (the scenario it ran)");
        let mut notes = record.version_notes(name);
        let copies = !record.files.is_empty();
        let scenario =
            aeromanip_core::sim::Scenario::from_record(&record.toml, &source, record.files)
                .map_err(|e| e.to_string())?;
        if !copies && !scenario.source_files.is_empty() {
            notes.push(format!(
                "the log '{name}' holds no copies of the files it ran on (an older \
                     aeromanip wrote it): they are read from disk, as they are now"
            ));
        }
        Ok(LoggedScenario { scenario, notes })
    })
}

/// A log's record of the scenario it ran.
struct ScenarioRecord {
    toml: String,
    /// The copies of the user's files it ran on.
    files: aeromanip_core::sim::SourceFiles,
    /// The version of aeromanip that wrote the log (its `aeromanip.run` record).
    version: Option<String>,
}

impl ScenarioRecord {
    /// The note that another version of aeromanip wrote the log `file`, if one did.
    fn version_notes(&self, file: &str) -> Vec<String> {
        let this = env!("CARGO_PKG_VERSION");
        let other = self.version.as_deref().filter(|v| *v != this);
        (other.into_iter())
            .map(|version| {
                format!(
                    "the log '{file}' was written by aeromanip {version}, and this is \
                     {this}: the run made again may differ"
                )
            })
            .collect()
    }
}

/// The scenario the MCAP log `bytes` of `file` ran (its `aeromanip.scenario` record),
/// read as `inspect` reads the log: a log cut short too (its metadata comes before its
/// messages).
fn scenario_record(file: &str, bytes: &[u8]) -> Result<ScenarioRecord, String> {
    let info = log_info(file, bytes)?;
    let named = |name: &str| info.metadata.iter().find(|m| m.name == name);
    let version = named("aeromanip.run").and_then(|m| m.metadata.get("aeromanip_version"));
    let record = named(crate::mcap_log::SCENARIO_RECORD).map(|m| &m.metadata);
    if let Some(n) = record.and_then(|m| m.get("inputs_given")) {
        return Err(format!(
            "the log '{file}' is of a run given {n} input(s) besides its scenario (a Python \
             Simulator's set-points, control inputs, rotor or joint commands, external \
             wrenches): its scenario alone \
             does not make it again (a pickled Simulator does)"
        ));
    }
    let Some(toml) = record.and_then(|m| m.get("toml")) else {
        return Err(format!(
            "the log '{file}' has no '{}' record to run again (one written before logs \
             carried their scenario, or not by aeromanip)",
            crate::mcap_log::SCENARIO_RECORD
        ));
    };
    let files = (record.into_iter().flatten())
        .filter_map(|(key, text)| {
            let path = key.strip_prefix(crate::mcap_log::FILE_KEY)?;
            Some((std::path::PathBuf::from(path), text.clone()))
        })
        .collect();
    Ok(ScenarioRecord {
        toml: toml.clone(),
        files,
        version: version.cloned(),
    })
}

/// `text` as one shell word: as it is when it is plain, else in single quotes.
fn shell_quoted(text: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_./+=:,@%".contains(c);
    match !text.is_empty() && text.chars().all(plain) {
        true => text.to_string(),
        false => format!("'{}'", text.replace('\'', r"'\''")),
    }
}

/// The metadata record at `index`, if it lies within `bytes` and reads.
fn read_metadata(bytes: &[u8], index: &mcap::records::MetadataIndex) -> Option<Metadata> {
    // `mcap::read::metadata` slices `offset..offset + length` unchecked.
    let end = index.offset.checked_add(index.length)?;
    (end <= bytes.len() as u64)
        .then(|| mcap::read::metadata(bytes, index).ok())
        .flatten()
}

/// The text of `inspect` for the MCAP log `bytes` read from `file`.
pub fn inspect_text(file: &str, bytes: &[u8]) -> Result<String, String> {
    let info = log_info(file, bytes)?;
    Ok(render(file, bytes.len(), &info))
}

/// `inspect --json` for the MCAP log `bytes` read from `file`: its metadata records as
/// they are (text by key), the run's summary as the JSON it was (`summary`, from the
/// `aeromanip.summary` record), its channels, and its time span in seconds.
pub fn inspect_json(file: &str, bytes: &[u8]) -> Result<serde_json::Value, String> {
    use serde_json::{json, Value};
    let info = log_info(file, bytes)?;
    let metadata: serde_json::Map<String, Value> = (info.metadata.iter())
        .map(|m| (m.name.clone(), json!(m.metadata)))
        .collect();
    let summary = (info.metadata.iter())
        .find(|m| m.name == "aeromanip.summary")
        .map(|m| {
            // Each value was written as its JSON text, a string as itself.
            let entries = m.metadata.iter().map(|(key, text)| {
                let value = serde_json::from_str(text).unwrap_or_else(|_| json!(text));
                (key.clone(), value)
            });
            Value::Object(entries.collect())
        });
    let channels: Vec<Value> = (info.channels.values())
        .map(|c| {
            json!({
                "topic": c.topic,
                "schema": c.schema,
                "encoding": c.encoding,
                "messages": c.messages,
            })
        })
        .collect();
    // Divided, not multiplied by 1e-9: 30 s of nanoseconds is then 30.0, not 30.000000000000004.
    let span = |pick: fn((u64, u64)) -> u64| info.span_ns.map(|s| pick(s) as f64 / 1e9);
    Ok(json!({
        "kind": "log",
        "file": file,
        "size_bytes": bytes.len(),
        "metadata": metadata,
        "summary": summary,
        "channels": channels,
        "messages": info.messages,
        "start_s": span(|(a, _)| a),
        "end_s": span(|(_, b)| b),
        "unreadable_metadata": info.unreadable_metadata,
        "cut_short": info.broken,
    }))
}

/// What the MCAP log `bytes` of `file` holds: from its summary section, or, where that is
/// missing or damaged (a log cut short), from its records as far as they go.
fn log_info(file: &str, bytes: &[u8]) -> Result<LogInfo, String> {
    if bytes.is_empty() {
        return Err(format!("'{file}' is empty"));
    }
    let not_mcap = |e: mcap::McapError| format!("'{file}' is not a readable MCAP log: {e}");
    // A damaged file must not panic the reader (a chunk claiming a size past what can be
    // allocated): that is one more way of not being readable.
    let guarded = |f: &dyn Fn() -> Result<LogInfo, mcap::McapError>| {
        quietly(f).unwrap_or_else(|_| Err(mcap::McapError::BadIndex))
    };
    match quietly(|| Summary::read(bytes)) {
        Ok(Ok(Some(summary))) => guarded(&|| Ok(from_summary(bytes, &summary))),
        // The magic bytes that end every MCAP file are missing: written only in part.
        _ if !bytes.ends_with(MAGIC) => guarded(&|| from_messages(bytes, "no end of file")),
        // No summary section, or a damaged one: read the messages themselves.
        Ok(Ok(None)) => guarded(&|| from_messages(bytes, "no summary section")),
        Ok(Err(e)) => {
            guarded(&|| from_messages(bytes, &format!("summary section unreadable: {e}")))
        }
        Err(_) => guarded(&|| from_messages(bytes, "summary section unreadable")),
    }
    .map_err(not_mcap)
}

/// `f()`, with a panic caught and not reported by the panic hook (on this thread; other
/// threads' panics are reported as before).
fn quietly<T>(f: impl FnOnce() -> T) -> std::thread::Result<T> {
    use std::cell::Cell;
    thread_local! {
        static QUIET: Cell<bool> = const { Cell::new(false) };
    }
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(Cell::get) {
                previous(info);
            }
        }));
    });
    let was = QUIET.with(|q| q.replace(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    QUIET.with(|q| q.set(was));
    result
}

fn from_summary(bytes: &[u8], summary: &Summary) -> LogInfo {
    let counts = summary
        .stats
        .as_ref()
        .map(|s| s.channel_message_counts.clone())
        .unwrap_or_default();
    let channels = summary
        .channels
        .iter()
        .map(|(id, c)| {
            let info = ChannelInfo {
                topic: c.topic.clone(),
                schema: c
                    .schema
                    .as_ref()
                    .map_or_else(String::new, |s| s.name.clone()),
                encoding: c.message_encoding.clone(),
                messages: counts.get(id).copied().unwrap_or(0),
            };
            (*id, info)
        })
        .collect();
    let (messages, span_ns) = match &summary.stats {
        Some(s) if s.message_count > 0 => (
            s.message_count,
            Some((s.message_start_time, s.message_end_time)),
        ),
        Some(s) => (s.message_count, None),
        None => (counts.values().sum(), None),
    };
    let (mut metadata, mut unreadable) = (Vec::new(), 0);
    for index in &summary.metadata_indexes {
        match read_metadata(bytes, index) {
            Some(m) => metadata.push(m),
            None => unreadable += 1,
        }
    }
    LogInfo {
        channels,
        messages,
        span_ns,
        metadata,
        unreadable_metadata: unreadable,
        broken: None,
    }
}

/// Reads every message (and metadata record) in order; stops at the first error, which
/// it reports in `broken`. Fails only when not even the file's header can be read.
fn from_messages(bytes: &[u8], why: &str) -> Result<LogInfo, mcap::McapError> {
    use mcap::read::{ChunkFlattener, Options};
    use mcap::records::Record;
    let mut info = LogInfo {
        channels: BTreeMap::new(),
        messages: 0,
        span_ns: None,
        metadata: Vec::new(),
        unreadable_metadata: 0,
        broken: None,
    };
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let records = ChunkFlattener::new_with_options(bytes, Options::IgnoreEndMagic.into())?;
    for (n, record) in records.enumerate() {
        let record = match record {
            Ok(r) => r,
            // Not even the header: not an MCAP file.
            Err(e) if n == 0 => return Err(e),
            Err(e) => {
                info.broken = Some(format!("{why}; the records stop: {e}"));
                break;
            }
        };
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                let channel = ChannelInfo {
                    topic: c.topic,
                    schema: schemas.get(&c.schema_id).cloned().unwrap_or_default(),
                    encoding: c.message_encoding,
                    messages: 0,
                };
                info.channels.insert(c.id, channel);
            }
            Record::Message { header, .. } => {
                if let Some(c) = info.channels.get_mut(&header.channel_id) {
                    c.messages += 1;
                }
                info.messages += 1;
                let t = header.log_time;
                info.span_ns = Some(info.span_ns.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
            }
            Record::Metadata(m) => info.metadata.push(m),
            _ => {}
        }
    }
    if info.broken.is_none() {
        info.broken = Some(why.into());
    }
    Ok(info)
}

fn render(file: &str, size: usize, info: &LogInfo) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "MCAP log {file}: {}", human_size(size));
    if let Some(why) = &info.broken {
        let _ = writeln!(
            out,
            "  read message by message ({why}): the log may be cut short"
        );
    }
    if info.unreadable_metadata > 0 {
        let n = info.unreadable_metadata;
        let _ = writeln!(
            out,
            "  {n} metadata record(s) indexed but unreadable (a damaged log)"
        );
    }
    for m in &info.metadata {
        let _ = writeln!(out, "  {}:", m.name);
        for (key, value) in &m.metadata {
            // A text of several lines (the scenario's TOML) goes below its key, indented;
            // the copies of the user's files are only named (a URDF is hundreds of lines).
            let file_copy = key.starts_with(crate::mcap_log::FILE_KEY);
            match value.contains('\n') {
                _ if file_copy => {
                    let (lines, bytes) = (value.lines().count(), value.len());
                    let _ = writeln!(out, "    {key} = (a copy: {lines} lines, {bytes} bytes)");
                }
                true => {
                    let _ = writeln!(out, "    {key} = ({} lines)", value.lines().count());
                    for line in value.lines() {
                        let _ = writeln!(out, "      {line}");
                    }
                }
                false => {
                    let _ = writeln!(out, "    {key} = {value}");
                }
            }
        }
        let rerun = !m.metadata.contains_key("inputs_given");
        if m.name == crate::mcap_log::SCENARIO_RECORD && rerun {
            let _ = writeln!(
                out,
                "    (`aeromanip run {}` runs it again)",
                shell_quoted(file)
            );
        }
    }
    let span = match info.span_ns {
        Some((a, b)) => format!("from t = {} s to {} s", seconds(a), seconds(b)),
        None if info.messages == 0 => "no message".into(),
        None => "time span unknown (no statistics record)".into(),
    };
    let _ = writeln!(
        out,
        "  {} on {}, {span}",
        counted(info.messages, "message"),
        counted(info.channels.len() as u64, "channel")
    );
    let width = info
        .channels
        .values()
        .map(|c| c.topic.len())
        .max()
        .unwrap_or(0);
    for c in info.channels.values() {
        let _ = writeln!(
            out,
            "    {:width$}  {:>8} {:<8}  {} ({})",
            c.topic,
            c.messages,
            if c.messages == 1 {
                "message"
            } else {
                "messages"
            },
            c.schema,
            c.encoding
        );
    }
    out
}

/// `n` and `noun`, plural unless `n` is 1.
fn counted(n: u64, noun: &str) -> String {
    match n {
        1 => format!("1 {noun}"),
        n => format!("{n} {noun}s"),
    }
}

/// A log time in ns as seconds, as messages give a run's times
/// ([`aeromanip_core::sim::time_text`]: to the nanosecond, three decimals at least).
fn seconds(ns: u64) -> String {
    aeromanip_core::sim::time_text(ns as f64 / 1e9)
}

fn human_size(bytes: usize) -> String {
    match bytes {
        b if b < 1024 => format!("{b} bytes"),
        b if b < 1024 * 1024 => format!("{:.1} KiB", b as f64 / 1024.0),
        b => format!("{:.1} MiB", b as f64 / (1024.0 * 1024.0)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_keep_the_nanoseconds_and_three_decimals() {
        assert_eq!(seconds(0), "0.000");
        assert_eq!(seconds(30_000_000_000), "30.000");
        assert_eq!(seconds(1_500_000_000), "1.500");
        assert_eq!(seconds(1_000_000_001), "1.000000001");
        assert_eq!(seconds(12_345_600_000), "12.3456");
    }

    /// A log another version of aeromanip wrote says so when its run is made again.
    #[test]
    fn a_record_of_another_version_says_so() {
        let record = |version: &str| ScenarioRecord {
            toml: String::new(),
            files: Default::default(),
            version: Some(version.into()),
        };
        assert!(record(env!("CARGO_PKG_VERSION"))
            .version_notes("x.mcap")
            .is_empty());
        let this = env!("CARGO_PKG_VERSION");
        let version = format!(
            "the log 'x.mcap' was written by aeromanip 0.0.1, and this is {this}: the run made \
             again may differ"
        );
        assert_eq!(record("0.0.1").version_notes("x.mcap"), [version]);
    }
}
