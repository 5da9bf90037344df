//! `microtexture devices`: the serial ports (and which one answers as the LED ring) and the
//! cameras this build can open.

use microtexture::device::{camera, ring};

use crate::ui::CliResult;

pub fn run() -> CliResult {
    let ports = ring::probe_ports()?;
    println!("serial ports:");
    if ports.is_empty() {
        println!("  none");
    }
    for (port, answer) in ports {
        let usb = port
            .usb_id
            .map(|(vid, pid)| format!(" USB {vid:04x}:{pid:04x}"))
            .unwrap_or_default();
        let description = port
            .description
            .map(|d| format!(" ({d})"))
            .unwrap_or_default();
        let ring = match answer {
            Ok(ring) => format!(
                "microtexture ring, {} LEDs, firmware {}",
                ring.led_count(),
                ring.firmware()
            ),
            Err(e) => format!("not the ring: {e}"),
        };
        println!("  {}{usb}{description}: {ring}", port.name);
    }
    println!("cameras:");
    if cfg!(not(feature = "camera")) {
        println!("  (this build has no camera support: build with --features camera)");
    }
    for (index, name, modes) in camera::list_cameras()? {
        println!("  {index}: {name}");
        for mode in modes {
            println!("      {mode}");
        }
    }
    Ok(())
}
