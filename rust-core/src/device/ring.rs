//! The LED ring: its serial protocol (version 1, specified in `samples/firmware/README.md` and
//! implemented by the Arduino sketch beside it), the host driver [`LedRing`] and port
//! discovery. [`crate::sim::ring::SimulatedRing`] speaks the same protocol on a pseudo-terminal,
//! so this driver is tested without hardware.
//!
//! The driver never leaves an LED on by accident: the handshake and [`LedRing::all_off`] switch
//! everything off, dropping a [`LedRing`] sends `OFF`, and the firmware's watchdog switches off
//! when the host stops talking.

use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use serialport::SerialPort;

use crate::error::{Error, Result};

/// The protocol version this driver speaks.
pub const PROTOCOL_VERSION: u32 = 1;
/// Serial speed of the ring.
pub const BAUD_RATE: u32 = 115_200;
/// Longest line either side sends.
pub const MAX_LINE: usize = 64;
/// How long the host waits for one reply.
pub const REPLY_TIMEOUT: Duration = Duration::from_millis(500);
/// How long the host keeps trying the handshake (boards reset when the port opens and take
/// ~1.5 s to boot).
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_millis(3000);
/// Idle time after which the firmware switches every LED off.
pub const WATCHDOG: Duration = Duration::from_millis(5000);
/// The first word of the handshake reply.
pub(crate) const GREETING: &str = "MICROTEXTURE-RING";
/// How many LEDs the shipped firmware drives (`LED_COUNT` of
/// `samples/firmware/microtexture_ring`): two chained rings of 8, LEDs 0–7 the high ring and
/// 8–15 the low one. A profile of the one-ring device names LEDs 0–7 only.
pub const FIRMWARE_LED_COUNT: usize = 16;

/// An LED colour, 0–255 per channel.
pub type Rgb = [u8; 3];

/// A connected, handshaken LED ring.
pub struct LedRing {
    port: Box<dyn SerialPort>,
    name: String,
    led_count: usize,
    firmware: String,
    /// Bytes received after the last complete line.
    pending: Vec<u8>,
}

impl std::fmt::Debug for LedRing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LedRing")
            .field("name", &self.name)
            .field("led_count", &self.led_count)
            .field("firmware", &self.firmware)
            .finish()
    }
}

impl LedRing {
    /// Opens the serial port `name` at [`BAUD_RATE`] and performs the handshake.
    pub fn open(name: &str) -> Result<LedRing> {
        let port = serialport::new(name, BAUD_RATE)
            .timeout(REPLY_TIMEOUT)
            .open()
            .map_err(|e| device_error(name, format!("cannot open the serial port: {e}")))?;
        LedRing::over(port, name)
    }

    /// Performs the handshake over an open port (a real one or a [`SimulatedRing`]'s).
    pub fn over(port: Box<dyn SerialPort>, name: &str) -> Result<LedRing> {
        let mut ring = LedRing {
            port,
            name: name.to_owned(),
            led_count: 0,
            firmware: String::new(),
            pending: Vec::new(),
        };
        ring.handshake()?;
        Ok(ring)
    }

    /// The first serial port whose device answers the handshake.
    pub fn detect() -> Result<LedRing> {
        let mut tried = Vec::new();
        for (_, answer) in probe_ports()? {
            match answer {
                Ok(ring) => return Ok(ring),
                Err(e) => tried.push(e.to_string()),
            }
        }
        Err(device_error(
            "LED ring",
            if tried.is_empty() {
                "no serial ports found: is the ring plugged in?".to_string()
            } else {
                format!("no port answered the handshake: {}", tried.join("; "))
            },
        ))
    }

    /// The port (or simulated peer) the ring answers on.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of LEDs the firmware drives.
    pub fn led_count(&self) -> usize {
        self.led_count
    }

    /// The firmware version the ring reported.
    pub fn firmware(&self) -> &str {
        &self.firmware
    }

    /// Sets LED `index` to `colour` (the others keep theirs).
    pub fn set(&mut self, index: usize, colour: Rgb) -> Result<()> {
        if index >= self.led_count {
            return Err(Error::parameter(
                "LED index",
                format!("{index}, but the ring has {} LEDs", self.led_count),
            ));
        }
        let [r, g, b] = colour;
        self.command(
            &format!("LED {index} {r} {g} {b}"),
            &format!("OK LED {index}"),
        )
    }

    /// Switches every LED off.
    pub fn all_off(&mut self) -> Result<()> {
        self.command("OFF", "OK OFF")
    }

    /// Lights only LED `index` with `colour`.
    pub fn only(&mut self, index: usize, colour: Rgb) -> Result<()> {
        self.all_off()?;
        self.set(index, colour)
    }

    fn handshake(&mut self) -> Result<()> {
        let deadline = Instant::now() + HANDSHAKE_TIMEOUT;
        while Instant::now() < deadline {
            self.send("HELLO")?;
            match self.reply() {
                Ok(line) => return self.accept_greeting(&line),
                Err(e) if is_timeout(&e) => continue, // still booting: ask again
                Err(e) => return Err(e),
            }
        }
        Err(self.error(format!(
            "no reply to HELLO within {} ms: is this the LED ring, with its firmware flashed?",
            HANDSHAKE_TIMEOUT.as_millis()
        )))
    }

    fn accept_greeting(&mut self, line: &str) -> Result<()> {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words[..] {
            [GREETING, version, "LEDS", count, "FIRMWARE", firmware] => {
                let version: u32 = version
                    .parse()
                    .map_err(|_| self.error(format!("malformed handshake `{line}`")))?;
                if version != PROTOCOL_VERSION {
                    return Err(self.error(format!(
                        "speaks protocol {version}, this program protocol {PROTOCOL_VERSION}: update the firmware or the program"
                    )));
                }
                self.led_count = count
                    .parse()
                    .ok()
                    .filter(|&n: &usize| n > 0)
                    .ok_or_else(|| self.error(format!("malformed LED count in `{line}`")))?;
                self.firmware = firmware.to_owned();
                Ok(())
            }
            _ => Err(self.error(format!(
                "answered `{}` to HELLO: not the microtexture ring firmware",
                printable(line)
            ))),
        }
    }

    /// Sends `command` and expects `expected`; an idempotent command is retried once after a
    /// timeout (a lost byte on the line), never after an `ERR`.
    fn command(&mut self, command: &str, expected: &str) -> Result<()> {
        let mut attempts = 0;
        loop {
            attempts += 1;
            self.send(command)?;
            match self.reply() {
                Ok(line) if line == expected => return Ok(()),
                Ok(line) if line.starts_with("ERR") => {
                    return Err(self.error(format!("`{command}` failed: {line}")))
                }
                Ok(line) => {
                    return Err(self.error(format!(
                        "`{command}`: expected `{expected}`, got `{}`",
                        printable(&line)
                    )))
                }
                Err(e) if is_timeout(&e) && attempts < 2 => continue,
                Err(e) => return Err(e),
            }
        }
    }

    fn send(&mut self, command: &str) -> Result<()> {
        let line = format!("{command}\n");
        self.port
            .write_all(line.as_bytes())
            .and_then(|()| self.port.flush())
            .map_err(|e| self.error(format!("cannot send `{command}`: {e}")))
    }

    /// The next line that is not an `EVENT`, within [`REPLY_TIMEOUT`].
    fn reply(&mut self) -> Result<String> {
        let deadline = Instant::now() + REPLY_TIMEOUT;
        loop {
            let line = self.line(deadline)?;
            if !line.starts_with("EVENT") && !line.is_empty() {
                return Ok(line);
            }
        }
    }

    fn line(&mut self, deadline: Instant) -> Result<String> {
        loop {
            if let Some(end) = self.pending.iter().position(|&b| b == b'\n') {
                let raw: Vec<u8> = self.pending.drain(..=end).collect();
                let text = String::from_utf8_lossy(&raw[..end]);
                return Ok(text.trim_end_matches('\r').to_owned());
            }
            if self.pending.len() > MAX_LINE {
                let garbage = String::from_utf8_lossy(&self.pending).into_owned();
                self.pending.clear();
                return Err(self.error(format!(
                    "garbled reply (no end of line within {MAX_LINE} bytes): `{}`",
                    printable(&garbage)
                )));
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(self.error(TIMEOUT_MESSAGE));
            }
            let _ = self.port.set_timeout(deadline - now);
            let mut buffer = [0u8; 64];
            match self.port.read(&mut buffer) {
                Ok(0) => return Err(self.error("the port closed (device unplugged?)")),
                Ok(n) => self.pending.extend_from_slice(&buffer[..n]),
                Err(e) if e.kind() == io::ErrorKind::TimedOut => {
                    return Err(self.error(TIMEOUT_MESSAGE))
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(self.error(format!("cannot read: {e} (device unplugged?)"))),
            }
        }
    }

    fn error(&self, message: impl Into<String>) -> Error {
        device_error(&self.name, message)
    }
}

impl Drop for LedRing {
    fn drop(&mut self) {
        if self.led_count > 0 {
            let _ = self.all_off();
        }
    }
}

const TIMEOUT_MESSAGE: &str = "no reply within the timeout";

fn is_timeout(error: &Error) -> bool {
    matches!(error, Error::Device { message, .. } if message == TIMEOUT_MESSAGE)
}

pub(crate) fn device_error(device: &str, message: impl Into<String>) -> Error {
    Error::Device {
        device: device.to_owned(),
        message: message.into(),
    }
}

/// Replaces control characters so a garbled reply prints on one line.
fn printable(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_control() { '�' } else { c })
        .collect()
}

/// A serial port on this machine.
#[derive(Debug, Clone, PartialEq)]
pub struct PortInfo {
    /// The port's system name (e.g. `/dev/ttyACM0`, `COM3`).
    pub name: String,
    /// USB vendor and product id, when the port is a USB device and the platform tells.
    pub usb_id: Option<(u16, u16)>,
    /// USB product or manufacturer description.
    pub description: Option<String>,
}

/// Every serial port with the outcome of a handshake on it, all ports at once (a port that
/// is not the ring costs the whole [`HANDSHAKE_TIMEOUT`]).
pub fn probe_ports() -> Result<Vec<(PortInfo, Result<LedRing>)>> {
    let ports = list_ports()?;
    Ok(std::thread::scope(|scope| {
        let probes: Vec<_> = ports
            .iter()
            .map(|port| scope.spawn(|| LedRing::open(&port.name)))
            .collect();
        ports
            .iter()
            .cloned()
            .zip(probes)
            .map(|(port, probe)| {
                let answer = probe
                    .join()
                    .unwrap_or_else(|_| Err(device_error(&port.name, "the probe failed")));
                (port, answer)
            })
            .collect()
    }))
}

/// The serial ports of this machine.
pub fn list_ports() -> Result<Vec<PortInfo>> {
    let ports = serialport::available_ports()
        .map_err(|e| device_error("serial ports", format!("cannot list: {e}")))?;
    Ok(ports
        .into_iter()
        .map(|port| {
            let (usb_id, description) = match port.port_type {
                serialport::SerialPortType::UsbPort(usb) => {
                    (Some((usb.vid, usb.pid)), usb.product.or(usb.manufacturer))
                }
                _ => (None, None),
            };
            PortInfo {
                name: port.port_name,
                usb_id,
                description,
            }
        })
        .collect())
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    use crate::sim::ring::{RingFault, RingFirmware, SimulatedRing};

    fn connect(fault: RingFault) -> (SimulatedRing, Result<LedRing>) {
        let (ring, port) = SimulatedRing::start(8, fault).unwrap();
        (ring, LedRing::over(port, "sim"))
    }

    #[test]
    fn driver_and_firmware_agree_on_the_protocol() {
        let (sim, ring) = connect(RingFault::None);
        let mut ring = ring.unwrap();
        assert_eq!((ring.led_count(), ring.firmware()), (8, "1.0.0-sim"));
        ring.only(3, [255, 200, 100]).unwrap();
        let lit: Vec<usize> = (0..8)
            .filter(|&k| sim.leds.lock().unwrap()[k] != [0; 3])
            .collect();
        assert_eq!(lit, vec![3]);
        assert_eq!(sim.leds.lock().unwrap()[3], [255, 200, 100]);
        ring.only(5, [10, 10, 10]).unwrap();
        assert_eq!(sim.leds.lock().unwrap()[3], [0; 3]);
        let e = ring.set(8, [1, 1, 1]).unwrap_err().to_string();
        assert!(e.contains("8 LEDs"), "{e}");
        drop(ring);
        assert!(
            !sim.any_on(),
            "dropping the driver must switch the LEDs off"
        );
    }

    /// The sketch's source, for what it and the simulated firmware must agree on.
    fn sketch() -> String {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../samples/firmware/microtexture_ring/microtexture_ring.ino"
        );
        std::fs::read_to_string(path).unwrap()
    }

    #[test]
    fn the_shipped_firmware_drives_sixteen_leds_and_the_simulated_one_answers_like_it() {
        let sketch = sketch();
        let count: usize = sketch
            .lines()
            .find_map(|l| l.strip_prefix("static const uint8_t LED_COUNT = "))
            .and_then(|rest| rest.trim_end_matches(';').parse().ok())
            .expect("LED_COUNT in the sketch");
        assert_eq!(count, FIRMWARE_LED_COUNT);
        // The replies the driver parses are spelled alike in the sketch and the simulation.
        for fragment in [
            "\"MICROTEXTURE-RING \"",
            "\" LEDS \"",
            "\" FIRMWARE \"",
            "\"ERR RANGE LED index \"",
            "\" but the ring has \"",
            "\"OK LED \"",
        ] {
            assert!(sketch.contains(fragment), "the sketch lacks {fragment}");
        }
        let (sim, port) = SimulatedRing::start(count, RingFault::None).unwrap();
        let mut ring = LedRing::over(port, "sim").unwrap();
        assert_eq!(ring.led_count(), 16);
        // The last LED of the low ring lights alone; one past it is refused by the driver, and
        // by the firmware when sent anyway.
        ring.only(15, [255, 255, 255]).unwrap();
        let lit: Vec<usize> = (0..16)
            .filter(|&k| sim.leds.lock().unwrap()[k] != [0; 3])
            .collect();
        assert_eq!(lit, vec![15]);
        let e = ring.set(16, [1, 1, 1]).unwrap_err().to_string();
        assert!(e.contains("16 LEDs"), "{e}");
        let firmware = RingFirmware::new(Arc::new(Mutex::new(vec![[0; 3]; count])), "t");
        assert_eq!(
            firmware.handle("LED 16 1 1 1"),
            "ERR RANGE LED index 16 but the ring has 16"
        );
        assert_eq!(firmware.handle("LED 15 1 2 3"), "OK LED 15");
    }

    #[test]
    fn firmware_rejects_malformed_commands() {
        let firmware = RingFirmware::new(Arc::new(Mutex::new(vec![[0; 3]; 8])), "t");
        assert!(firmware.handle("LED 9 1 1 1").starts_with("ERR RANGE"));
        assert!(firmware.handle("LED 1 300 1 1").starts_with("ERR SYNTAX"));
        assert!(firmware.handle("LED 1 1 1").starts_with("ERR SYNTAX"));
        assert!(firmware.handle("BLINK").starts_with("ERR UNKNOWN"));
        assert!(firmware.handle(&"X".repeat(65)).starts_with("ERR LENGTH"));
        assert_eq!(firmware.handle("PING"), "OK PING");
    }

    #[test]
    fn faulty_peers_give_clear_errors() {
        let (_, ring) = connect(RingFault::Foreign);
        let e = ring.unwrap_err().to_string();
        assert!(
            e.contains("$GPGGA") && e.contains("not the microtexture ring"),
            "{e}"
        );
        let (_, ring) = connect(RingFault::Garbled);
        let e = ring.unwrap_err().to_string();
        assert!(e.contains("garbled"), "{e}");
        let (sim, ring) = connect(RingFault::ErrorOnLed);
        let e = ring.unwrap().only(2, [9, 9, 9]).unwrap_err().to_string();
        assert!(e.contains("ERR HARDWARE"), "{e}");
        assert!(!sim.any_on());
        let (_sim, ring) = connect(RingFault::VanishAfter(2));
        let mut ring = ring.unwrap();
        ring.all_off().unwrap();
        let e = ring.set(1, [5, 5, 5]).unwrap_err().to_string();
        assert!(e.contains("unplugged") || e.contains("no reply"), "{e}");
    }

    #[test]
    fn silent_port_times_out() {
        let started = Instant::now();
        let (_, ring) = connect(RingFault::Silent);
        let e = ring.unwrap_err().to_string();
        assert!(e.contains("no reply to HELLO"), "{e}");
        assert!(started.elapsed() >= HANDSHAKE_TIMEOUT);
    }

    #[test]
    fn watchdog_switches_off_when_the_host_goes_quiet() {
        let (sim, port) =
            SimulatedRing::start_with_watchdog(8, RingFault::None, Duration::from_millis(150))
                .unwrap();
        let mut ring = LedRing::over(port, "sim").unwrap();
        ring.only(0, [50, 50, 50]).unwrap();
        assert!(sim.any_on());
        std::thread::sleep(Duration::from_millis(400));
        assert!(!sim.any_on(), "the watchdog left an LED on");
        // The host skips the unsolicited EVENT line and carries on.
        ring.only(1, [50, 50, 50]).unwrap();
        assert!(sim.any_on());
    }
}
