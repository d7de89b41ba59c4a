//! Scratch.
use veer_analysis::{Setup, analyse};
fn main() {
    let p = veer_assist::preset::paper_table1();
    for scale in [30.0, 100.0, 300.0] {
        for u in [0.2, 0.3, 0.5, 1.0, 1.2, 1.5, 2.0, 3.0] {
            let s = Setup::from_preset(&p, u, 0.35).with_steer_scale(scale);
            let r = analyse(&s).unwrap();
            println!(
                "scale {scale} u {u}: eig {:?} crit {:?}",
                r.eigenvalues
                    .iter()
                    .map(|e| (format!("{:.4}", e.re), format!("{:.4}", e.im)))
                    .collect::<Vec<_>>(),
                r.critical_speed_mps
            );
        }
    }
    let s = Setup::from_preset(&p, 0.3, 0.35).with_steer_scale(0.0);
    let r = analyse(&s).unwrap();
    println!("{:?} {:?}", r.eigenvalues, r.critical_speed_mps);
}
