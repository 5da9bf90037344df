//! A simulated LED ring: the firmware's state machine ([`RingFirmware`], the sketch's
//! `handle`) served on a pseudo-terminal ([`SimulatedRing`]), so the real driver
//! ([`crate::device::LedRing`]) is what the tests exercise — including a ring that is silent,
//! not ours, garbled, answers `ERR`, or vanishes.

use std::io::{self, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serialport::SerialPort;

use crate::device::ring::{device_error, Rgb, GREETING, MAX_LINE, PROTOCOL_VERSION, WATCHDOG};
use crate::error::Result;

/// The ring firmware's state machine (the sketch's `handle`), line in, reply out.
#[derive(Debug)]
pub struct RingFirmware {
    leds: Arc<Mutex<Vec<Rgb>>>,
    firmware: String,
}

impl RingFirmware {
    /// Firmware driving `leds`, reporting `firmware` as its version.
    pub fn new(leds: Arc<Mutex<Vec<Rgb>>>, firmware: &str) -> RingFirmware {
        RingFirmware {
            leds,
            firmware: firmware.to_owned(),
        }
    }

    fn all_off(&self) {
        self.leds.lock().expect("LED state").fill([0; 3]);
    }

    /// The reply to one command line (without its `\n`).
    pub fn handle(&self, line: &str) -> String {
        if line.len() > MAX_LINE {
            return format!("ERR LENGTH line longer than {MAX_LINE} characters");
        }
        let count = self.leds.lock().expect("LED state").len();
        let words: Vec<&str> = line.split(' ').collect();
        match words[..] {
            ["HELLO"] => {
                self.all_off();
                format!(
                    "{GREETING} {PROTOCOL_VERSION} LEDS {count} FIRMWARE {}",
                    self.firmware
                )
            }
            ["OFF"] => {
                self.all_off();
                "OK OFF".into()
            }
            ["PING"] => "OK PING".into(),
            ["LED", ..] => {
                let numbers: Option<Vec<u8>> = words[1..].iter().map(|w| w.parse().ok()).collect();
                match numbers.as_deref() {
                    Some(&[index, r, g, b]) if usize::from(index) < count => {
                        self.leds.lock().expect("LED state")[usize::from(index)] = [r, g, b];
                        format!("OK LED {index}")
                    }
                    Some(&[index, ..]) if words.len() == 5 => {
                        format!("ERR RANGE LED index {index} but the ring has {count}")
                    }
                    _ => "ERR SYNTAX expected LED <index> <red> <green> <blue>, each 0-255".into(),
                }
            }
            _ => format!("ERR UNKNOWN {line}"),
        }
    }
}

/// How a [`SimulatedRing`] misbehaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RingFault {
    /// Speaks the protocol correctly.
    None,
    /// Never answers.
    Silent,
    /// Answers every line like a GPS receiver: some other device on the port.
    Foreign,
    /// Answers with line noise.
    Garbled,
    /// Answers `ERR …` to every `LED` command.
    ErrorOnLed,
    /// Closes its end of the line after this many commands (the cable pulled mid-scan).
    VanishAfter(usize),
}

/// A ring on the far side of a pseudo-terminal, running [`RingFirmware`] (with its watchdog)
/// in a thread. `leds` is what the LEDs show now — a simulated camera looks at it.
pub struct SimulatedRing {
    /// The LEDs' colours, as the firmware has set them.
    pub leds: Arc<Mutex<Vec<Rgb>>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl SimulatedRing {
    /// Starts a ring of `led_count` LEDs with the firmware's [`WATCHDOG`]; returns it and the
    /// host's end of the line.
    #[cfg(unix)]
    pub fn start(
        led_count: usize,
        fault: RingFault,
    ) -> Result<(SimulatedRing, Box<dyn SerialPort>)> {
        SimulatedRing::start_with_watchdog(led_count, fault, WATCHDOG)
    }

    /// [`SimulatedRing::start`] with another watchdog period.
    #[cfg(unix)]
    pub fn start_with_watchdog(
        led_count: usize,
        fault: RingFault,
        watchdog: Duration,
    ) -> Result<(SimulatedRing, Box<dyn SerialPort>)> {
        let (host, mut device) = serialport::TTYPort::pair()
            .map_err(|e| device_error("simulated ring", format!("no pseudo-terminal: {e}")))?;
        device
            .set_timeout(Duration::from_millis(20))
            .map_err(|e| device_error("simulated ring", e.to_string()))?;
        let leds = Arc::new(Mutex::new(vec![[0u8; 3]; led_count]));
        let stop = Arc::new(AtomicBool::new(false));
        let firmware = RingFirmware::new(Arc::clone(&leds), "1.0.0-sim");
        let thread_stop = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            serve(&mut device, &firmware, &fault, watchdog, &thread_stop);
        });
        let ring = SimulatedRing {
            leds,
            stop,
            thread: Some(thread),
        };
        Ok((ring, Box::new(host)))
    }

    /// Whether any LED is lit.
    pub fn any_on(&self) -> bool {
        self.leds
            .lock()
            .expect("LED state")
            .iter()
            .any(|c| c.iter().any(|&v| v > 0))
    }
}

impl Drop for SimulatedRing {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// The simulated firmware's loop: read lines, answer, enforce the watchdog.
#[cfg(unix)]
fn serve(
    port: &mut serialport::TTYPort,
    firmware: &RingFirmware,
    fault: &RingFault,
    watchdog: Duration,
    stop: &AtomicBool,
) {
    let mut line = Vec::new();
    let mut commands = 0usize;
    let mut last_command = Instant::now();
    let mut buffer = [0u8; 64];
    let answer = |port: &mut serialport::TTYPort, text: &str| {
        let _ = port.write_all(text.as_bytes());
        let _ = port.flush();
    };
    answer(port, "EVENT READY\n");
    while !stop.load(Ordering::Relaxed) {
        let n = match port.read(&mut buffer) {
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::TimedOut => 0,
            Err(_) => return,
        };
        for &byte in &buffer[..n] {
            if byte == b'\r' {
                continue;
            }
            if byte != b'\n' {
                line.push(byte);
                continue;
            }
            let text = String::from_utf8_lossy(&line).into_owned();
            line.clear();
            last_command = Instant::now();
            commands += 1;
            match fault {
                RingFault::None => answer(port, &(firmware.handle(&text) + "\n")),
                RingFault::Silent => {}
                RingFault::Foreign => answer(port, "$GPGGA,123519,4807.038,N,01131.000,E,1,08*47\n"),
                RingFault::Garbled => answer(port, "\u{1b}\u{7f}~~#x\u{3}q\u{18}\u{7}%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%"),
                RingFault::ErrorOnLed if text.starts_with("LED") => {
                    answer(port, "ERR HARDWARE strip not responding\n")
                }
                RingFault::ErrorOnLed => answer(port, &(firmware.handle(&text) + "\n")),
                RingFault::VanishAfter(limit) if commands > *limit => {
                    firmware.all_off();
                    return; // drops nothing here; the caller's drop closes the line
                }
                RingFault::VanishAfter(_) => answer(port, &(firmware.handle(&text) + "\n")),
            }
        }
        let lit = firmware
            .leds
            .lock()
            .expect("LED state")
            .iter()
            .any(|c| c != &[0; 3]);
        if lit && last_command.elapsed() > watchdog {
            firmware.all_off();
            answer(port, "EVENT WATCHDOG\n");
        }
    }
}
