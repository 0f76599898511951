//! A register-level fake I2C chip for the device tests: 256 registers behind one address, with
//! the auto-incrementing register pointer these chips share (a write sets the pointer from its
//! first byte and stores the rest; a read returns registers from the pointer on).

use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, NoAcknowledgeSource, Operation};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FakeError(pub ErrorKind);

impl embedded_hal::i2c::Error for FakeError {
    fn kind(&self) -> ErrorKind {
        self.0
    }
}

pub struct FakeChip {
    pub address: u8,
    pub registers: [u8; 256],
    pointer: u8,
    /// Every (register, value) written, in order.
    pub writes: Vec<(u8, u8)>,
    /// Called after every written byte, to model a chip's side effects (a reset command).
    pub on_write: fn(&mut [u8; 256], u8, u8),
    /// When set, every transfer fails with this error (a chip that stopped answering).
    pub fail: Option<ErrorKind>,
}

impl FakeChip {
    pub fn new(address: u8) -> Self {
        FakeChip {
            address,
            registers: [0; 256],
            pointer: 0,
            writes: Vec::new(),
            on_write: |_, _, _| {},
            fail: None,
        }
    }

    /// Sets registers from `start` on.
    pub fn set(&mut self, start: u8, bytes: &[u8]) {
        for (i, b) in bytes.iter().enumerate() {
            self.registers[start as usize + i] = *b;
        }
    }

    /// The last value written to `register`.
    pub fn written(&self, register: u8) -> Option<u8> {
        self.writes
            .iter()
            .rev()
            .find(|(r, _)| *r == register)
            .map(|(_, v)| *v)
    }
}

impl ErrorType for FakeChip {
    type Error = FakeError;
}

impl I2c for FakeChip {
    fn transaction(
        &mut self,
        address: u8,
        operations: &mut [Operation<'_>],
    ) -> Result<(), Self::Error> {
        if let Some(kind) = self.fail {
            return Err(FakeError(kind));
        }
        if address != self.address {
            return Err(FakeError(ErrorKind::NoAcknowledge(
                NoAcknowledgeSource::Address,
            )));
        }
        for operation in operations {
            match operation {
                Operation::Write(bytes) => {
                    let Some((&first, rest)) = bytes.split_first() else {
                        continue;
                    };
                    self.pointer = first;
                    for &b in rest {
                        self.registers[self.pointer as usize] = b;
                        self.writes.push((self.pointer, b));
                        (self.on_write)(&mut self.registers, self.pointer, b);
                        self.pointer = self.pointer.wrapping_add(1);
                    }
                }
                Operation::Read(buffer) => {
                    for b in buffer.iter_mut() {
                        *b = self.registers[self.pointer as usize];
                        self.pointer = self.pointer.wrapping_add(1);
                    }
                }
            }
        }
        Ok(())
    }
}
