use pkm_core::certify::{certify, CertifyOptions};
use pkm_core::check::CheckOptions;
use pkm_core::feasibility::Tolerance;
use pkm_core::trajectory::builtin;
use pkm_core::Model;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let m = Model::preset(&args[1]).unwrap();
    let m = if args.len() > 3 {
        let v: Vec<f64> = args[3].split(',').map(|x| x.parse().unwrap()).collect();
        m.with_geometry(pkm_core::robot::Geometry::from_array(v.try_into().unwrap()))
            .unwrap()
    } else {
        m
    };
    let t = builtin(&args[2]).unwrap();
    let mut o = CertifyOptions::new(CheckOptions::of(&m));
    if args.len() > 4 {
        o.tolerance = Some(Tolerance::new(1.0, 0.5).unwrap());
    }
    let c = certify(&m, &t, &o).unwrap();
    print!("{}", c.to_text());
}
