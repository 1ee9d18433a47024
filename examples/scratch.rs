use fretting::mesh::PunchMesh;
use fretting::model::Model;
use fretting::stepping::*;
use fretting::surface::Profile;
use std::time::Instant;
fn main() -> Result<(), fretting::Error> {
    for (size, patch, outer, depth) in [(1.0, 10, 10, 20), (3.0, 10, 14, 24), (3.0, 15, 15, 26), (9.0, 20, 20, 30)] {
        let t = Instant::now();
        let model = Model::punch(Profile::paper_punch(1)?, PunchMesh { size, patch, outer, depth })?;
        let mut s = model.solver(Tribology { mu: 0.0, wear: 0.0 }, SolverOptions::default())?;
        let setup = t.elapsed().as_secs_f64();
        let t = Instant::now();
        for inc in 1..=10 {
            s.step(1.0, Load::Patterns(&[]), Foundation { d_n: 7e-5 * inc as f64 / 10.0, ..Default::default() })?;
        }
        let el = t.elapsed().as_secs_f64();
        let est = 210e9 / (1.0 - 0.09);
        let d: f64 = 7e-5;
        let p_h = 4.0 / 3.0 * est * 10.0 * d.powf(1.5) / 4.0;
        let p0 = 2.0 * est * (100.0 * d).sqrt() / (std::f64::consts::PI * 100.0);
        let r = s.resultant();
        // radius along y = 0
        let pr = s.pressure();
        let line: Vec<(f64, f64)> = (0..s.n_nodes()).filter(|&i| model.surface.st[i][1] == 0.0).map(|i| (model.surface.st[i][0], pr[i])).collect();
        let k = line.iter().rposition(|x| x.1 > 0.0).unwrap();
        let (r1, p1, r2, p2) = (line[k-1].0, line[k-1].1, line[k].0, line[k].1);
        let a2 = r1*r1 + p1*p1*(r2*r2 - r1*r1)/(p1*p1 - p2*p2);
        println!("size {size} patch {patch} outer {outer} depth {depth}: F {:+.2}% pmax {:+.2}% a {:+.2}% setup {setup:.2}s step {:.2}ms", 100.0*(r[0]/p_h-1.0), 100.0*(s.max_pressure()/p0-1.0), 100.0*(a2.sqrt()/(100.0*d).sqrt()-1.0), el*100.0);
    }
    Ok(())
}
