//! Firmata (StandardFirmata on an Arduino Uno): our own codec and client.
//!
//! Protocol facts (framing, the 7-bit rule, StandardFirmata's limits) as summarised in the
//! project's hardware notes: messages are MIDI-like, every data byte is 7-bit, 14-bit values go
//! LSB group first, 8-bit bytes inside sysex go as two 7-bit bytes.
pub mod client;
pub mod codec;
#[cfg(any(test, feature = "fake-board"))]
pub mod fake;

pub use client::{FirmataClient, FirmataError, FirmataI2c};

/// A serial read that ended without data but without a fault either (the port's timeout, a
/// non-blocking port with nothing yet, a signal): try again.
pub(crate) fn no_data_yet(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::TimedOut
            | std::io::ErrorKind::WouldBlock
            | std::io::ErrorKind::Interrupted
    )
}
pub use codec::{I2cMode, Message, Parser, PinMode, Role};
