//! The few CDR (OMG XCDR1, as ROS 2's rmw layers write it) reads the supported messages need.
//! Every read is bounds-checked; nothing is allocated from a length field.

/// Why a payload could not be decoded, without the topic (the caller adds it).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum CdrError {
    /// Fewer than 4 bytes: no encapsulation header.
    NoHeader(usize),
    /// An encapsulation other than plain CDR (big or little endian).
    Encapsulation([u8; 2]),
    /// A read needs more bytes than are left.
    Truncated {
        what: &'static str,
        offset: usize,
        need: usize,
        have: usize,
    },
    /// A string's length field claims more bytes than are left, or no room for its NUL.
    BadString {
        offset: usize,
        length: u32,
        have: usize,
    },
    /// More bytes than alignment padding after the message's last field.
    Trailing { extra: usize },
}

impl std::fmt::Display for CdrError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CdrError::NoHeader(len) => write!(
                f,
                "{len} bytes, too short for the 4-byte CDR encapsulation header"
            ),
            CdrError::Encapsulation([a, b]) => write!(
                f,
                "encapsulation {a:#04x} {b:#04x} is not plain CDR (0x00 0x01 little endian or 0x00 0x00 big endian)"
            ),
            CdrError::Truncated {
                what,
                offset,
                need,
                have,
            } => write!(
                f,
                "truncated: {what} at byte {offset} of the CDR body needs {need} bytes, {have} left"
            ),
            CdrError::BadString {
                offset,
                length,
                have,
            } => write!(
                f,
                "the string at byte {offset} of the CDR body claims {length} bytes, {have} left"
            ),
            CdrError::Trailing { extra } => write!(
                f,
                "{extra} bytes after the message's last field (more than alignment padding): not this message type"
            ),
        }
    }
}

/// A cursor over a CDR body (the bytes after the 4-byte encapsulation header, to which
/// alignment is relative).
pub(crate) struct CdrReader<'a> {
    body: &'a [u8],
    position: usize,
    little_endian: bool,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header: 0x00 0x01 is CDR little endian, 0x00 0x00 big endian.
    /// The two option bytes after it are ignored.
    pub(crate) fn new(payload: &'a [u8]) -> Result<Self, CdrError> {
        let (header, body) = payload
            .split_at_checked(4)
            .ok_or(CdrError::NoHeader(payload.len()))?;
        let little_endian = match [header[0], header[1]] {
            [0x00, 0x01] => true,
            [0x00, 0x00] => false,
            other => return Err(CdrError::Encapsulation(other)),
        };
        Ok(Self {
            body,
            position: 0,
            little_endian,
        })
    }

    fn remaining(&self) -> usize {
        self.body.len() - self.position
    }

    /// Skips the padding before a primitive of `size` bytes (a power of two, at most 8).
    fn align(&mut self, size: usize, what: &'static str) -> Result<(), CdrError> {
        let padding = (size - self.position % size) % size;
        if padding > self.remaining() {
            return Err(self.truncated(what, padding));
        }
        self.position += padding;
        Ok(())
    }

    fn truncated(&self, what: &'static str, need: usize) -> CdrError {
        CdrError::Truncated {
            what,
            offset: self.position,
            need,
            have: self.remaining(),
        }
    }

    fn take<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], CdrError> {
        self.align(N, what)?;
        let bytes = self
            .body
            .get(self.position..self.position + N)
            .ok_or_else(|| self.truncated(what, N))?;
        let mut out = [0u8; N];
        out.copy_from_slice(bytes);
        self.position += N;
        Ok(out)
    }

    pub(crate) fn read_u32(&mut self, what: &'static str) -> Result<u32, CdrError> {
        let bytes = self.take::<4>(what)?;
        Ok(if self.little_endian {
            u32::from_le_bytes(bytes)
        } else {
            u32::from_be_bytes(bytes)
        })
    }

    pub(crate) fn read_i32(&mut self, what: &'static str) -> Result<i32, CdrError> {
        let bytes = self.take::<4>(what)?;
        Ok(if self.little_endian {
            i32::from_le_bytes(bytes)
        } else {
            i32::from_be_bytes(bytes)
        })
    }

    pub(crate) fn read_f64(&mut self, what: &'static str) -> Result<f64, CdrError> {
        let bytes = self.take::<8>(what)?;
        Ok(if self.little_endian {
            f64::from_le_bytes(bytes)
        } else {
            f64::from_be_bytes(bytes)
        })
    }

    /// Reads `N` consecutive f64.
    pub(crate) fn read_f64s<const N: usize>(
        &mut self,
        what: &'static str,
    ) -> Result<[f64; N], CdrError> {
        let mut out = [0.0; N];
        for value in &mut out {
            *value = self.read_f64(what)?;
        }
        Ok(out)
    }

    /// Skips a string: a uint32 length that counts the terminating NUL, then the bytes. The
    /// length is checked against the bytes left before anything is skipped.
    pub(crate) fn skip_string(&mut self, what: &'static str) -> Result<(), CdrError> {
        let length = self.read_u32(what)?;
        let offset = self.position;
        let have = self.remaining();
        match usize::try_from(length) {
            Ok(n) if n <= have => {
                self.position += n;
                Ok(())
            }
            _ => Err(CdrError::BadString {
                offset,
                length,
                have,
            }),
        }
    }

    /// The message ends here: at most 7 bytes of padding may follow.
    pub(crate) fn finish(&self) -> Result<(), CdrError> {
        match self.remaining() {
            extra @ 8.. => Err(CdrError::Trailing { extra }),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_is_relative_to_the_body() {
        // LE header, then u32 1, 4 bytes padding, f64 2.0.
        let mut payload = vec![0, 1, 0, 0];
        payload.extend_from_slice(&1u32.to_le_bytes());
        payload.extend_from_slice(&[0xAA; 4]);
        payload.extend_from_slice(&2.0f64.to_le_bytes());
        let mut reader = CdrReader::new(&payload).unwrap();
        assert_eq!(reader.read_u32("a").unwrap(), 1);
        assert_eq!(reader.read_f64("b").unwrap(), 2.0);
        reader.finish().unwrap();
    }

    #[test]
    fn big_endian_reads() {
        let mut payload = vec![0, 0, 0, 0];
        payload.extend_from_slice(&(-3i32).to_be_bytes());
        payload.extend_from_slice(&[0; 4]);
        payload.extend_from_slice(&1.5f64.to_be_bytes());
        let mut reader = CdrReader::new(&payload).unwrap();
        assert_eq!(reader.read_i32("a").unwrap(), -3);
        assert_eq!(reader.read_f64("b").unwrap(), 1.5);
    }

    #[test]
    fn refuses_other_encapsulations_and_short_payloads() {
        assert_eq!(
            CdrReader::new(&[0, 7, 0, 0]).err(),
            Some(CdrError::Encapsulation([0, 7]))
        );
        assert_eq!(CdrReader::new(&[0, 1]).err(), Some(CdrError::NoHeader(2)));
    }

    #[test]
    fn a_string_longer_than_the_body_is_refused() {
        let mut payload = vec![0, 1, 0, 0];
        payload.extend_from_slice(&u32::MAX.to_le_bytes());
        payload.extend_from_slice(b"ab\0");
        let mut reader = CdrReader::new(&payload).unwrap();
        assert!(matches!(
            reader.skip_string("s"),
            Err(CdrError::BadString {
                length: u32::MAX,
                ..
            })
        ));
    }

    #[test]
    fn truncated_f64_is_refused() {
        let payload = [0, 1, 0, 0, 1, 2, 3];
        let mut reader = CdrReader::new(&payload).unwrap();
        assert!(matches!(
            reader.read_f64("x"),
            Err(CdrError::Truncated {
                need: 8,
                have: 3,
                ..
            })
        ));
    }
}
