//! The hash of checkpoint checksums, model fingerprints and scene identities.

/// FNV-1a over 64-bit words: each step is a bijection of the hash, so an image that
/// differs in any one word (or byte) always hashes differently.
#[derive(Debug, Clone, Copy)]
pub struct Hasher(u64);

impl Default for Hasher {
    fn default() -> Self {
        Hasher(0xcbf29ce484222325)
    }
}

impl Hasher {
    pub fn word(&mut self, w: u64) -> &mut Self {
        self.0 = (self.0 ^ w).wrapping_mul(0x100000001b3);
        self
    }
    pub fn reals(&mut self, v: &[f64]) -> &mut Self {
        v.iter().for_each(|x| {
            self.word(x.to_bits());
        });
        self
    }
    pub fn bytes(&mut self, b: &[u8]) -> &mut Self {
        self.word(b.len() as u64);
        for c in b.chunks(8) {
            let mut w = [0u8; 8];
            w[..c.len()].copy_from_slice(c);
            self.word(u64::from_le_bytes(w));
        }
        self
    }
    pub fn finish(&self) -> u64 {
        self.0
    }
}
