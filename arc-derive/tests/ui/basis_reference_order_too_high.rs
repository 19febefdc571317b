arc_derive::plant! {
    mod demo {
        plant {
            n = 2;
            m = 0;
            d = [1.0];
            basis = [(yr1 / 0.01).tanh(), yr3 * y];
        }
        observer {
            poles = [-20.0, -20.0];
        }
        adaptation {
            theta_min  = [-3.0, -1.0, 1.0, -1.0, -1.0];
            theta_max  = [0.0, 1.0, 5.0, 1.0, 1.0];
            theta_init = [-1.0, 0.0, 2.0, 0.0, 0.0];
            gamma      = [1.0, 1.0, 1.0, 1.0, 1.0];
        }
        step {
            g = 2.0;
            eps1 = 1.0;
            eps2 = 1.0;
            c_phi = [0.1, 0.1, 0.1, 0.1, 0.1];
        }
        step {
            g = 2.0;
            eps1 = 1.0;
            eps2 = 1.0;
            c_phi = [0.1, 0.1, 0.1, 0.1, 0.1];
            c_theta = [1.0, 1.0, 1.0, 1.0, 1.0];
        }
        controller {
            sample_time = 1e-3;
        }
    }
}

fn main() {}
