//! Shared helpers of the integration tests: Hertz's solution as a tuple and
//! measurements on the symmetry line of a quarter model.
#![allow(dead_code)]
use fretting::analytic::Hertz;
use fretting::stepping::Solver;
use fretting::surface::ContactSurface;

/// Hertz for a rigid sphere of radius `r` indented `d` into a half-space of plane
/// modulus `e_star`: (total force, contact radius, maximum pressure).
pub fn hertz(e_star: f64, r: f64, d: f64) -> (f64, f64, f64) {
    let h = Hertz::indented(e_star, r, d);
    (h.force, h.radius, h.max_pressure)
}

/// Contact radius along the symmetry line t = 0: Hertz's p^2 is linear in s^2, so
/// the last two loaded nodes extrapolate to the zero of p^2.
pub fn contact_radius(s: &Solver, surf: &ContactSurface) -> f64 {
    let p = s.pressure();
    let line: Vec<(f64, f64)> =
        (0..surf.len()).filter(|&i| surf.st[i][1] == 0.0).map(|i| (surf.st[i][0], p[i])).collect();
    let k = line.iter().rposition(|x| x.1 > 0.0).expect("no contact on the symmetry line");
    assert!(k >= 1 && k + 1 < line.len(), "contact reaches the patch edge");
    let ((r1, p1), (r2, p2)) = (line[k - 1], line[k]);
    (r1 * r1 + p1 * p1 * (r2 * r2 - r1 * r1) / (p1 * p1 - p2 * p2)).sqrt()
}

/// Radius of the stick zone along t = 0: midway between the last sticking node and
/// the first slipping one.
pub fn stick_radius(s: &Solver, surf: &ContactSurface) -> f64 {
    use fretting::laws::Status;
    let line: Vec<usize> = (0..surf.len()).filter(|&i| surf.st[i][1] == 0.0).collect();
    let k =
        line.iter().rposition(|&i| s.state().status[i] == Status::Stick).expect("no stick zone");
    0.5 * (surf.st[line[k]][0] + surf.st[line[k + 1]][0])
}

/// A seeded xorshift64* generator for the property tests: a case is its seed.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        // xorshift64*
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545F4914F6CDD1D)
    }
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    pub fn normal3(&mut self) -> [f64; 3] {
        loop {
            let v = [self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0)];
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if n > 0.1 && n <= 1.0 {
                return v.map(|x| x / n);
            }
        }
    }
}
