//! The 32-byte MAVLink 2 signing key: parsed from one line of text, loaded from a private file.
//!
//! A key line is either 64 hexadecimal characters (the key itself, either case) or a passphrase
//! whose SHA-256 is the key. The passphrase rule is the one MAVProxy's `signing key PASSPHRASE`
//! and QGroundControl's signing-key setting use: SHA-256 over the passphrase's bytes (UTF-8;
//! MAVProxy only takes ASCII), nothing added. Surrounding whitespace (including the line end) is
//! trimmed first: MAVProxy splits its command line on whitespace, so a passphrase it can use
//! never starts or ends with a space. A passphrase of exactly 64 hex characters reads as a hex
//! key; a key that cannot be written as a passphrase can always be written in hex.

use sha2::{Digest, Sha256};
use std::fmt;
use std::path::{Path, PathBuf};

/// Length of a signing key in bytes.
pub const KEY_LEN: usize = 32;

/// A MAVLink 2 signing secret. `Debug` never prints the bytes.
#[derive(Clone, PartialEq, Eq)]
pub struct SigningKey([u8; KEY_LEN]);

impl fmt::Debug for SigningKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("SigningKey(..)")
    }
}

/// Why a key line is not a usable key.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyError {
    /// Nothing but whitespace.
    #[error("the signing key is empty: write 64 hex characters or a passphrase on one line")]
    Empty,
    /// More than one non-empty line.
    #[error(
        "the signing key has {lines} non-empty lines: write 64 hex characters or a passphrase on one line"
    )]
    SeveralLines {
        /// Non-empty lines found.
        lines: usize,
    },
    /// The all-zero key, which MAVLink reserves for "signing disabled".
    #[error(
        "the signing key is all zeros, which MAVLink reserves for 'signing disabled': choose another key"
    )]
    AllZero,
}

impl SigningKey {
    /// The key with these bytes.
    pub fn from_bytes(bytes: [u8; KEY_LEN]) -> Self {
        Self(bytes)
    }

    /// SHA-256 of the passphrase's UTF-8 bytes (MAVProxy's and QGroundControl's rule).
    pub fn from_passphrase(passphrase: &str) -> Self {
        Self(Sha256::digest(passphrase.as_bytes()).into())
    }

    /// Parses a key line (see the module doc): 64 hex characters, or a passphrase.
    ///
    /// # Errors
    /// [`KeyError`] for empty text, several non-empty lines, or the all-zero key.
    pub fn parse(text: &str) -> Result<Self, KeyError> {
        let lines = text.lines().filter(|l| !l.trim().is_empty()).count();
        if lines > 1 {
            return Err(KeyError::SeveralLines { lines });
        }
        let line = text.trim();
        if line.is_empty() {
            return Err(KeyError::Empty);
        }
        let key = match parse_hex_key(line) {
            Some(bytes) => Self(bytes),
            None => Self::from_passphrase(line),
        };
        if key.is_zero() {
            return Err(KeyError::AllZero);
        }
        Ok(key)
    }

    /// The key's bytes.
    pub fn as_bytes(&self) -> &[u8; KEY_LEN] {
        &self.0
    }

    /// Whether every byte is zero (SETUP_SIGNING's "disable signing").
    pub fn is_zero(&self) -> bool {
        self.0.iter().all(|b| *b == 0)
    }

    /// The key as 64 lowercase hex characters: the line [`SigningKey::parse`] reads back, for
    /// persisting a key received by SETUP_SIGNING.
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// 64 hex characters → 32 bytes; anything else → `None`.
fn parse_hex_key(line: &str) -> Option<[u8; KEY_LEN]> {
    let digits = line.as_bytes();
    if digits.len() != 2 * KEY_LEN {
        return None;
    }
    let mut out = [0u8; KEY_LEN];
    for (byte, pair) in out.iter_mut().zip(digits.chunks_exact(2)) {
        let hi = char::from(pair[0]).to_digit(16)?;
        let lo = char::from(pair[1]).to_digit(16)?;
        *byte = u8::try_from(hi * 16 + lo).ok()?;
    }
    Some(out)
}

/// Why a key file was refused.
#[derive(Debug, thiserror::Error)]
pub enum KeyFileError {
    /// The file could not be read.
    #[error("cannot read signing key file {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Group or others may access the file.
    #[error(
        "signing key file {} has mode {mode:04o} but must be private (0600): run `chmod 600 {}`",
        path.display(),
        path.display()
    )]
    NotPrivate {
        /// The file.
        path: PathBuf,
        /// Its permission bits.
        mode: u32,
    },
    /// The contents are not a key.
    #[error("signing key file {}: {source}", path.display())]
    Key {
        /// The file.
        path: PathBuf,
        /// What is wrong with the line.
        source: KeyError,
    },
}

/// Reads a key file: refuses it, as ssh does with private keys, when group or others have any
/// permission on it (mode must be 0600 or 0400), then parses its one line with
/// [`SigningKey::parse`]. Plain `std::fs` (the only I/O in the signing module); the command line
/// calls it once at start.
///
/// # Errors
/// [`KeyFileError`], whose message is one line naming the file, the problem and the fix.
pub fn load_key_file(path: &Path) -> Result<SigningKey, KeyFileError> {
    let read_err = |source| KeyFileError::Read { path: path.to_path_buf(), source };
    check_private(path).map_err(|e| match e {
        Private::Io(source) => read_err(source),
        Private::Mode(mode) => KeyFileError::NotPrivate { path: path.to_path_buf(), mode },
    })?;
    let text = std::fs::read_to_string(path).map_err(read_err)?;
    SigningKey::parse(&text)
        .map_err(|source| KeyFileError::Key { path: path.to_path_buf(), source })
}

enum Private {
    Io(std::io::Error),
    Mode(u32),
}

#[cfg(unix)]
fn check_private(path: &Path) -> Result<(), Private> {
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(path).map_err(Private::Io)?.permissions().mode() & 0o7777;
    if mode & 0o077 != 0 { Err(Private::Mode(mode)) } else { Ok(()) }
}

#[cfg(not(unix))]
fn check_private(path: &Path) -> Result<(), Private> {
    std::fs::metadata(path).map(|_| ()).map_err(Private::Io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_and_passphrase_lines() {
        let hex = "00112233445566778899AABBCCDDEEFF00112233445566778899aabbccddeeff\n";
        let k = SigningKey::parse(hex).expect("hex key");
        assert_eq!(k.as_bytes()[1], 0x11);
        assert_eq!(k.as_bytes()[31], 0xff);
        assert_eq!(SigningKey::parse(&k.to_hex()).expect("round trip"), k);
        // SHA-256("abc"), the FIPS 180-2 example.
        let abc = SigningKey::parse("  abc \r\n").expect("passphrase");
        assert_eq!(
            abc.to_hex(),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        // 63 hex characters is a passphrase, not a key.
        assert_eq!(
            SigningKey::parse(&hex.trim()[1..]),
            Ok(SigningKey::from_passphrase(&hex.trim()[1..]))
        );
    }

    #[test]
    fn refuses_empty_multi_line_and_zero_keys() {
        assert_eq!(SigningKey::parse(" \n\n"), Err(KeyError::Empty));
        assert_eq!(SigningKey::parse("one\ntwo\n"), Err(KeyError::SeveralLines { lines: 2 }));
        assert_eq!(SigningKey::parse(&"0".repeat(64)), Err(KeyError::AllZero));
        assert_eq!(format!("{:?}", SigningKey::from_passphrase("x")), "SigningKey(..)");
    }
}
