//! `microtexture devices`: the serial ports (and which one answers as the LED ring) and the
//! cameras this build can open.

use clap::Args;
use microtexture::device::camera;
use microtexture::device::ring::{self, PortInfo};

use crate::ui::CliResult;

/// What `devices` does to the serial ports.
#[derive(Args)]
pub struct DevicesArgs {
    /// Open every serial port and send the ring's HELLO to find the ring. Off by default:
    /// opening a port resets most Arduinos and disturbs whatever else is attached (a printer).
    #[arg(long)]
    probe: bool,
}

pub fn run(args: DevicesArgs) -> CliResult {
    println!("serial ports:");
    let ports: Vec<(PortInfo, Option<String>)> = if args.probe {
        ring::probe_ports()?
            .into_iter()
            .map(|(port, answer)| {
                let answer = match answer {
                    Ok(ring) => format!(
                        "microtexture ring, {} LEDs, firmware {}",
                        ring.led_count(),
                        ring.firmware()
                    ),
                    Err(e) => format!("not the ring: {e}"),
                };
                (port, Some(answer))
            })
            .collect()
    } else {
        ring::list_ports()?.into_iter().map(|p| (p, None)).collect()
    };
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
        let answer = answer.map(|a| format!(": {a}")).unwrap_or_default();
        println!("  {}{usb}{description}{answer}", port.name);
    }
    if !args.probe {
        println!("  (not opened; --probe asks each whether it is the LED ring)");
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
