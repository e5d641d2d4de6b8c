//! `lcmtool`: the stack's LCM traffic at a terminal.
//!
//! ```text
//! lcmtool types                          every type with its fingerprint
//! lcmtool echo [CHANNEL_REGEX]           decoded messages as JSON lines
//! lcmtool pub CHANNEL TYPE JSON          encode JSON, sign it, publish it
//! lcmtool log2json FILE                  an lcm-logger log as JSON lines
//! lcmtool json2log JSONL FILE            JSON lines back into a log
//! lcmtool keygen --out FILE              a new shared key (mode 0600)
//! ```
//!
//! `pub` signs a message whose type has an `auth` field (`grasp.plan_t`, `task_request_t`,
//! `executor_status_t`, …) with the key of `--key-file FILE` or `$GRASP_STACK_KEY_FILE`, as
//! sender `lcmtool` (`--sender`); the JSON may leave `auth` out.
//! Without a key such a message is published as the JSON gives it (unsigned, unless the JSON
//! carries a tag), with a warning; `--insecure` says that is meant and drops the warning.
//! `echo --verify` checks the tags of what it prints with the same key (docs/security.md).
//!
//! A message of a type this build does not know is printed with its fingerprint and its bytes
//! in hex, never dropped; `json2log` writes such lines back byte for byte.
//!
//! The JSON (docs/lcmtool.md): non-finite numbers are the strings `"NaN"`, `"Infinity"`,
//! `"-Infinity"` (`lcm::json`), so that `log2json | json2log` gives back the same bytes;
//! `pub` and `json2log` take the contract's constant names where an integer goes
//! (`"task": "TASK_PICK_AND_DROP"`), and `echo --names` and `log2json --names` print them.
//! `json2log` writes its log whole or not at all.

mod jsonl;
mod names;
mod signing;

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};

use jsonl::{event_to_json, json_to_event, Error};

#[derive(Parser, Debug)]
#[command(
    name = "lcmtool",
    version,
    about = "List, watch, publish and convert the stack's LCM messages"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Every message type with its fingerprint (hex).
    Types {
        /// One JSON object per line instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Print decoded messages as JSON lines: {"channel", "utime", "type", "msg"}.
    Echo {
        /// LCM channel regular expression (anchored at both ends).
        #[arg(default_value = ".*")]
        channel_regex: String,
        /// LCM URL (default: $LCM_DEFAULT_URL, then LCM's default).
        #[arg(long)]
        lcm_url: Option<String>,
        /// Exit after this many messages.
        #[arg(long)]
        count: Option<u64>,
        /// Exit after this many seconds.
        #[arg(long)]
        timeout: Option<f64>,
        /// Check each signed message with the key of --key-file (or $GRASP_STACK_KEY_FILE) and
        /// add "auth": "ok" or the reason it would be refused.
        #[arg(long)]
        verify: bool,
        /// The key file for --verify (64 hex characters).
        #[arg(long, value_name = "FILE", env = auth::KEY_ENV)]
        key_file: Option<PathBuf>,
        /// Print a field that owns constants by the constant's name ("state": "STATE_DONE"),
        /// see docs/lcmtool.md.
        #[arg(long)]
        names: bool,
    },
    /// Encode a JSON message, sign it if its type has an `auth` field, and publish it.
    ///
    /// A type with `auth` (plan_t, task_request_t, executor_status_t, …) is signed with the key
    /// of --key-file (or $GRASP_STACK_KEY_FILE); its JSON may leave `auth` out. Without a key it
    /// is published as the JSON gives it (unsigned unless the JSON carries a tag) with a warning;
    /// --insecure publishes it so without the warning. An integer field takes the name of one
    /// of its type's constants of that integer type ("task": "TASK_PICK_AND_DROP"); a float
    /// takes "NaN", "Infinity", "-Infinity".
    Pub {
        /// The channel to publish on.
        channel: String,
        /// The message type, e.g. grasp.task_request_t (or just task_request_t).
        #[arg(name = "TYPE")]
        type_name: String,
        /// The message as JSON; `-` reads it from standard input, `@FILE` from a file.
        json: String,
        /// LCM URL (default: $LCM_DEFAULT_URL, then LCM's default).
        #[arg(long)]
        lcm_url: Option<String>,
        /// The key to sign with, for a type with an `auth` field.
        #[command(flatten)]
        key: auth::KeyArgs,
        /// The sender name a signed message carries.
        #[arg(long, default_value = "lcmtool")]
        sender: String,
    },
    /// Write a new random shared key (64 hex characters) to a new file, mode 0600. Every
    /// process of the stack then takes `--key-file FILE` (or GRASP_STACK_KEY_FILE=FILE).
    Keygen {
        /// The key file to create; an existing file is never overwritten.
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
    },
    /// Print an LCM log file as JSON lines: {"event", "channel", "utime", "type", "msg"}.
    Log2json {
        /// The log file (as written by lcm-logger).
        file: PathBuf,
        /// Only events on channels matching this regular expression (anchored).
        #[arg(long)]
        channel: Option<String>,
        /// Print a field that owns constants by the constant's name ("state": "STATE_DONE"),
        /// see docs/lcmtool.md.
        #[arg(long)]
        names: bool,
    },
    /// Write JSON lines (as log2json prints them) into an LCM log file. Each event keeps the
    /// number its line gives ("event"); a line without one is numbered after the previous
    /// event (from 0), so log2json then json2log gives back the same file, byte for byte.
    ///
    /// Constant names and "NaN", "Infinity", "-Infinity" are read as `pub` reads them. The log
    /// is written to a temporary file next to FILE and renamed to FILE only when every line
    /// has been written: on an error, the line is named and FILE is left as it was.
    Json2log {
        /// The JSON lines file; `-` for standard input.
        jsonl: PathBuf,
        /// The log file to write.
        file: PathBuf,
    },
}

fn main() {
    cli_support::init_logging("warn");
    let cli = Cli::parse();
    cli_support::end_quietly_on_broken_pipe();
    if let Err(e) = run(cli) {
        eprintln!("lcmtool: {e}");
        std::process::exit(1);
    }
}

fn stdout_line(v: &serde_json::Value) -> Result<(), Error> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{v}").and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        // A closed pipe (`| head`) ends the output quietly.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(Error::Io("standard output".into(), e)),
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    let registry = &lcmtypes::REGISTRY;
    match cli.command {
        Command::Types { json } => {
            for t in registry.types() {
                if json {
                    stdout_line(&serde_json::json!({
                        "type": t.name,
                        "fingerprint": format!("{:#018x}", t.fingerprint),
                    }))?;
                } else {
                    println!("{:<28} {:#018x}", t.name, t.fingerprint);
                }
            }
            Ok(())
        }
        Command::Echo {
            channel_regex,
            lcm_url,
            count,
            timeout,
            verify,
            key_file,
            names,
        } => {
            let mut checker = if verify {
                let path = key_file.ok_or_else(|| {
                    Error::Usage(format!(
                        "--verify needs a key: give --key-file FILE or set {}=FILE",
                        auth::KEY_ENV
                    ))
                })?;
                Some(signing::EchoVerifier::new(auth::Key::read(&path)?))
            } else {
                None
            };
            let lcm = lcm::Lcm::new(lcm_url.as_deref())?;
            let sub = lcm.subscribe_raw(&channel_regex)?;
            let handler = lcm.spawn_handler(Duration::from_millis(50));
            // On stderr, so that scripts (and tests) know when nothing sent from now on is missed.
            eprintln!(
                "lcmtool echo: listening for {channel_regex} on {}",
                if lcm.url().is_empty() {
                    "LCM's default URL"
                } else {
                    lcm.url()
                }
            );
            let deadline = timeout.map(|t| Instant::now() + Duration::from_secs_f64(t.max(0.0)));
            let mut seen = 0u64;
            while count.is_none_or(|c| seen < c) {
                let wait = match deadline {
                    Some(d) => match d.checked_duration_since(Instant::now()) {
                        Some(w) => w,
                        None => break,
                    },
                    None => Duration::from_millis(200),
                };
                match sub
                    .receiver()
                    .recv_timeout(wait.min(Duration::from_millis(200)))
                {
                    Ok(m) => {
                        let mut line =
                            event_to_json(registry, None, &m.channel, m.recv_utime, &m.data, names);
                        if let Some(c) = checker.as_mut() {
                            if let Some(verdict) = c.check(&m.channel, &m.data) {
                                line["auth"] = serde_json::Value::String(verdict);
                            }
                        }
                        stdout_line(&line)?;
                        seen += 1;
                    }
                    Err(crossbeam_timeout) if crossbeam_timeout.is_timeout() => {
                        if handler.is_finished() {
                            break;
                        }
                    }
                    Err(_) => break,
                }
            }
            handler.stop()?;
            Ok(())
        }
        Command::Pub {
            channel,
            type_name,
            json,
            lcm_url,
            key,
            sender,
        } => {
            let info = jsonl::find_type(registry, &type_name)?;
            let text = match json.as_str() {
                "-" => std::io::read_to_string(std::io::stdin())
                    .map_err(|e| Error::Io("standard input".into(), e))?,
                s if s.starts_with('@') => std::fs::read_to_string(&s[1..])
                    .map_err(|e| Error::Io(s[1..].to_string(), e))?,
                s => s.to_string(),
            };
            let mut value: serde_json::Value = serde_json::from_str(&text)
                .map_err(|e| Error::Json(format!("the message for {}", info.name), e))?;
            names::resolve_names((info.schema)(), &mut value)?;
            let data = match signing::signer_of(info.name) {
                Some(sign) => {
                    let security = match key.security() {
                        Ok(s) => s,
                        Err(auth::Error::NoKey) => {
                            eprintln!(
                                "lcmtool pub: warning: no key (--key-file FILE or {}=FILE): \
                                 publishing {} unsigned; a receiver with a key refuses it",
                                auth::KEY_ENV,
                                info.name
                            );
                            auth::Security::Insecure
                        }
                        Err(e) => return Err(e.into()),
                    };
                    match security {
                        auth::Security::Keyed(k) => {
                            let mut signer = auth::Signer::new(&auth::Security::Keyed(k), &sender);
                            sign(value, &channel, &mut signer)?
                        }
                        // As the JSON gives it: a test may craft its own `auth`.
                        auth::Security::Insecure => (info.encode_json)(value)?,
                    }
                }
                None => (info.encode_json)(value)?,
            };
            let lcm = lcm::Lcm::new(lcm_url.as_deref())?;
            lcm.publish_raw(&channel, &data)?;
            Ok(())
        }
        Command::Keygen { out } => {
            auth::Key::generate()?.write_new(&out)?;
            eprintln!(
                "lcmtool keygen: wrote a new key to {} (mode 0600); give it to every process \
                 with --key-file {0} or {}={0}",
                out.display(),
                auth::KEY_ENV
            );
            Ok(())
        }
        Command::Log2json {
            file,
            channel,
            names,
        } => {
            let filter = channel
                .map(|c| regex::Regex::new(&format!("^(?:{c})$")))
                .transpose()
                .map_err(|e| Error::Usage(format!("bad --channel regex: {e}")))?;
            for event in lcm::log::LogReader::open(&file)? {
                let event = event?;
                if filter.as_ref().is_some_and(|f| !f.is_match(&event.channel)) {
                    continue;
                }
                stdout_line(&event_to_json(
                    registry,
                    Some(event.event_number),
                    &event.channel,
                    event.utime,
                    &event.data,
                    names,
                ))?;
            }
            Ok(())
        }
        Command::Json2log { jsonl, file } => json2log(registry, &jsonl, &file)
            .map_err(|e| Error::NotWritten(file.display().to_string(), Box::new(e))),
    }
}

/// `json2log`: every line of `jsonl` into a temporary log next to `file`, renamed to `file`
/// when all went well; on an error the temporary file is removed and `file` left as it was.
fn json2log(
    registry: &lcm::Registry,
    jsonl: &std::path::Path,
    file: &std::path::Path,
) -> Result<(), Error> {
    let (input, input_name): (Box<dyn BufRead>, String) = if jsonl.as_os_str() == "-" {
        (
            Box::new(std::io::BufReader::new(std::io::stdin())),
            "standard input".into(),
        )
    } else {
        let f =
            std::fs::File::open(jsonl).map_err(|e| Error::Io(jsonl.display().to_string(), e))?;
        (
            Box::new(std::io::BufReader::new(f)),
            jsonl.display().to_string(),
        )
    };
    let mut writer = NumberedLogWriter::create(file)?;
    for (i, line) in input.lines().enumerate() {
        let where_ = format!("{input_name} line {}", i + 1);
        let line = line.map_err(|e| Error::Io(where_.clone(), e))?;
        if line.trim().is_empty() {
            continue;
        }
        let value: serde_json::Value =
            serde_json::from_str(&line).map_err(|e| Error::Json(where_.clone(), e))?;
        let event =
            json_to_event(registry, value).map_err(|e| Error::Line(where_.clone(), Box::new(e)))?;
        writer
            .write(&event)
            .map_err(|e| Error::Line(where_, Box::new(e)))?;
    }
    writer.finish()
}

/// Writes an LCM log file as [`lcm::log::LogWriter`] does (the same format: sync word, event
/// number, utime, channel length, data length, channel, data; all big-endian), but with the
/// event numbers `json2log`'s input gives, where `LogWriter` numbers the events itself; and
/// atomically: into a new temporary file in the same directory, renamed to the log's path by
/// [`NumberedLogWriter::finish`], removed if the writer is dropped before.
struct NumberedLogWriter {
    temp: TempFile,
    file: std::io::BufWriter<std::fs::File>,
    next_event: i64,
}

/// A new file next to `path` that is removed when dropped, unless renamed to `path`.
struct TempFile {
    /// The temporary file (removed on drop while set).
    temp: Option<PathBuf>,
    /// Where it goes.
    path: PathBuf,
}

impl TempFile {
    /// Creates `.NAME.PID-K.tmp` in `path`'s directory (a name nobody else has: created
    /// exclusively, with the permissions a new file of `File::create` gets).
    fn create(path: &std::path::Path) -> Result<(TempFile, std::fs::File), Error> {
        let io = |source| lcm::Error::LogIo {
            path: path.to_path_buf(),
            source,
        };
        let name = path.file_name().ok_or_else(|| {
            io(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a file name",
            ))
        })?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut k = 0u32;
        loop {
            let mut temp_name = std::ffi::OsString::from(".");
            temp_name.push(name);
            temp_name.push(format!(".{}-{k}.tmp", std::process::id()));
            let temp = dir.join(temp_name);
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temp)
            {
                Ok(f) => {
                    return Ok((
                        TempFile {
                            temp: Some(temp),
                            path: path.to_path_buf(),
                        },
                        f,
                    ))
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && k < 100 => k += 1,
                Err(e) => return Err(io(e).into()),
            }
        }
    }

    /// Renames the file to its path.
    fn persist(mut self) -> Result<(), Error> {
        let temp = self.temp.take().expect("set until persisted");
        if let Err(source) = std::fs::rename(&temp, &self.path) {
            let _ = std::fs::remove_file(&temp);
            return Err(lcm::Error::LogIo {
                path: self.path.clone(),
                source,
            }
            .into());
        }
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if let Some(t) = self.temp.take() {
            let _ = std::fs::remove_file(t);
        }
    }
}

impl NumberedLogWriter {
    fn create(path: &std::path::Path) -> Result<NumberedLogWriter, Error> {
        let (temp, file) = TempFile::create(path)?;
        Ok(NumberedLogWriter {
            temp,
            file: std::io::BufWriter::new(file),
            next_event: 0,
        })
    }

    /// Appends `event`, numbered as it says, else after the previous one.
    fn write(&mut self, event: &jsonl::JsonEvent) -> Result<(), Error> {
        let channel = event.channel.as_bytes();
        if channel.is_empty() || channel.len() > lcm::log::MAX_CHANNEL_LEN {
            return Err(lcm::Error::Unencodable {
                field: "channel",
                what: format!("channel name of {} bytes cannot be logged", channel.len()),
            }
            .into());
        }
        let data_len = i32::try_from(event.data.len()).map_err(|_| lcm::Error::Unencodable {
            field: "data",
            what: format!("{} bytes is too large for a log event", event.data.len()),
        })?;
        let number = event.event.unwrap_or(self.next_event);
        let mut h = Vec::with_capacity(28 + channel.len());
        h.extend_from_slice(&lcm::log::SYNC_WORD.to_be_bytes());
        h.extend_from_slice(&number.to_be_bytes());
        h.extend_from_slice(&event.utime.to_be_bytes());
        h.extend_from_slice(&(channel.len() as i32).to_be_bytes());
        h.extend_from_slice(&data_len.to_be_bytes());
        h.extend_from_slice(channel);
        let io = |source| lcm::Error::LogIo {
            path: self.temp.path.clone(),
            source,
        };
        self.file.write_all(&h).map_err(io)?;
        self.file.write_all(&event.data).map_err(io)?;
        self.next_event = number.saturating_add(1);
        Ok(())
    }

    /// Flushes the log to the disk and renames it into place.
    fn finish(self) -> Result<(), Error> {
        let io = |source| lcm::Error::LogIo {
            path: self.temp.path.clone(),
            source,
        };
        let file = self.file.into_inner().map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)?;
        drop(file);
        self.temp.persist()
    }
}
