use fretting::model::Model;
use fretting::stepping::*;
use fretting::surface::Profile;
use std::time::Instant;
fn main() -> Result<(), fretting::Error> {
    let model = Model::paper_punch(Profile::paper_punch(1)?, 1)?;
    for (mu, k, pen) in [(0.0, 0.0, Penalty::ScaleFree(1.0)), (0.3, 1e-11, Penalty::ScaleFree(1.0)), (0.3, 1e-11, Penalty::PerWeight(1e12)), (0.3, 1e-11, Penalty::ScaleFree(0.1)), (0.3, 1e-11, Penalty::ScaleFree(10.0))] {
        let mut opts = SolverOptions::default();
        opts.penalty = pen;
        let mut s = model.solver(Tribology { mu, wear: k }, opts)?;
        let t = Instant::now();
        let (mut it, mut ls) = (0, 0);
        for inc in 1..=40 {
            let r = s.step(1.0, Load::Patterns(&[]), Foundation { d_n: 7e-5 * inc as f64 / 40.0, ..Default::default() })?;
            it += r.newton.iterations; ls += r.newton.line_search_reductions;
        }
        let el = t.elapsed().as_secs_f64();
        let est = 210e9 / (1.0 - 0.09);
        let d: f64 = 7e-5;
        let p_h = 4.0 / 3.0 * est * 10.0 * d.powf(1.5) / 4.0;
        let p0 = 2.0 * est * (100.0 * d).sqrt() / (std::f64::consts::PI * 100.0);
        let r = s.resultant();
        println!("mu {mu} pen {pen:?}: F {:.4e} (Hertz {:.4e}, {:+.2}%), pmax {:.4e} (p0 {:.4e} {:+.2}%), area {:.4e} (pi a^2/4 {:.4e}) it/inc {:.2} ls/it {:.2} time/inc {:.3} ms, stick {} slip {} open {} kkt {:?}",
            r[0], p_h, 100.0*(r[0]/p_h-1.0), s.max_pressure(), p0, 100.0*(s.max_pressure()/p0-1.0), s.contact_area(), std::f64::consts::PI*100.0*d/4.0, it as f64/40.0, ls as f64/it as f64, el*1e3/40.0, s.state().last.stick, s.state().last.slip, s.state().last.open, s.kkt());
    }
    Ok(())
}
