arc_derive::plant! {
    /// A small plant with no basis.
    pub mod demo {
        plant {
            n = 2;
            m = 0;
            d = [1.0];
        }
        observer {
            poles = [-20.0, -20.0];
        }
        adaptation {
            theta_min  = [-3.0, -1.0, 1.0];
            theta_max  = [0.0, 1.0, 5.0];
            theta_init = [-1.0, 0.0, 2.0];
            gamma      = [1.0, 1.0, 1.0];
        }
        step {
            g = 2.0;
            eps1 = 1.0;
            eps2 = 1.0;
            c_phi = [0.1, 0.1, 0.1];
        }
        step {
            g = 2.0;
            eps1 = 1.0;
            eps2 = 1.0;
            c_phi = [0.1, 0.1, 0.1];
            c_theta = [1.0, 1.0, 1.0];
        }
        controller {
            sample_time = 1e-3;
        }
    }
}

fn main() {
    let mut ctl = demo::Controller::new();
    for k in 0..100 {
        let t = k as f64 * demo::SAMPLE_TIME;
        let u = ctl.step(t, 0.01 * t, &[0.0; demo::RHO + 1]).expect("finite sample");
        assert!(u.is_finite());
    }
    assert_eq!((demo::N, demo::P, demo::DIM_THETA, demo::RHO), (2, 0, 3, 2));
}
