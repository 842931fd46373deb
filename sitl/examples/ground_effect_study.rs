//! The ground/ceiling-effect study of `docs/ground-ceiling-effect.md` (seed Ex. 3): runs the
//! closed-loop hovers, the open-loop tilt cases and the table-edge sweep, prints the figures as
//! Markdown tables and draws the PNGs into `docs/img/ground-effect/`.
//!
//! ```text
//! cargo run --release -p sitl --example ground_effect_study
//! ```

use std::path::{Path, PathBuf};

use firmware::airframe::{Airframe, MAX_ROTORS};
use firmware::so3::{euler_zyx, rot_from_euler_zyx};
use firmware::state::VehicleState;
use firmware::{Mat3, Vec3};
use plotters::style::RGBColor;
use sitl::headless::output::Summary;
use sitl::headless::plot::{draw_figure, Chart, FigureStyle, Line, PANEL_STYLE};
use sitl::headless::runner::run_scenario;
use sitl::headless::scenario::Scenario;
use sitl::physics::environment::{
    ceiling_effect_gain, ground_effect_gain, BoxSurface, Environment, DEFAULT_CEILING_K1,
};
use sitl::physics::plant::{Plant, PlantParams};

const M: f64 = 1.5;
const WEIGHT_N: f64 = M * 9.81;
const RHO: f64 = 0.12;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scenario(name: &str) -> Scenario {
    let p = root().join("scenarios/ground-effect").join(name);
    Scenario::from_file(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn run(sc: &Scenario) -> (Summary, sitl::headless::output::Recorder) {
    let r = run_scenario(sc).unwrap_or_else(|e| panic!("{e}"));
    (r.summary, r.recorder)
}

fn mean_gain(s: &Summary) -> f64 {
    let g = &s.environment.as_ref().unwrap().mean_rotor_thrust_gain;
    g.iter().sum::<f64>() / g.len() as f64
}

fn iris_plant(env: Environment, s: VehicleState) -> Plant {
    let inertia = Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225));
    let mut p = PlantParams::new(Airframe::quad_x(), M, inertia);
    p.environment = env;
    Plant::new(p, s).unwrap()
}

fn hover_speeds() -> [f64; MAX_ROTORS] {
    [(WEIGHT_N / (4.0 * Airframe::quad_x().rotors()[0].c_t)).sqrt(); MAX_ROTORS]
}

/// The study's figure layout: one 1000 x 620 px chart.
const STUDY_STYLE: FigureStyle = FigureStyle {
    chart_px: (1000, 620),
    y_label_area: 80,
    tick_labels: false,
    ..PANEL_STYLE
};

fn plot(path: &Path, title: &str, x_desc: &str, y_desc: &str, lines: &[Line]) {
    let (mut x0, mut x1) = (f64::MAX, f64::MIN);
    for (x, _) in lines.iter().flat_map(|l| &l.points) {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
    }
    let chart = Chart {
        title: title.to_string(),
        y_label: y_desc.to_string(),
        lines: lines.to_vec(),
        y_range: None,
    };
    draw_figure(
        path,
        &[chart],
        1,
        (x0, x1),
        x_desc,
        &STUDY_STYLE,
        usize::MAX,
    )
    .unwrap();
    println!("wrote {}", path.display());
}

const RED: RGBColor = RGBColor(214, 39, 40);
const BLUE: RGBColor = RGBColor(31, 119, 180);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const ORANGE: RGBColor = RGBColor(255, 127, 14);

fn main() {
    let img = root().join("docs/img/ground-effect");
    std::fs::create_dir_all(&img).unwrap();
    let k2 = 0.5 * RHO;

    // 1. The two gains against distance.
    let xs: Vec<f64> = (0..=400).map(|i| i as f64 * 0.02).collect();
    let raw_ground: Vec<(f64, f64)> = xs
        .iter()
        .filter(|x| **x > 0.3)
        .map(|x| (*x, (1.0 / (1.0 - (1.0 / (4.0 * x)).powi(2))).min(2.0)))
        .collect();
    plot(
        &img.join("gains.png"),
        "Thrust gain vs distance to the surface (rho = 0.12 m)",
        "distance / rotor radius  (h/rho ground, d/rho ceiling)",
        "k = T_in / T_out",
        &[
            Line {
                label: "ground, eq. (26) unclamped".into(),
                points: raw_ground,
                color: Some(ORANGE),
                markers: false,
            },
            Line {
                label: "ground, eq. (26) as simulated (h >= rho/2)".into(),
                points: xs
                    .iter()
                    .map(|x| (*x, ground_effect_gain(x * RHO, RHO)))
                    .collect(),
                color: Some(RED),
                markers: false,
            },
            Line {
                label: "ceiling, eq. (27), k1 = 12, k2 = rho/2".into(),
                points: xs
                    .iter()
                    .map(|x| {
                        (
                            *x,
                            ceiling_effect_gain(x * RHO, RHO, DEFAULT_CEILING_K1, k2),
                        )
                    })
                    .collect(),
                color: Some(BLUE),
                markers: false,
            },
        ],
    );

    // 2. Closed-loop hover thrust against the formulas.
    println!("\n### Hover thrust near the ground (closed loop, hover-near-ground.toml)\n");
    println!("| reference h/rho | held h [m] | held h/rho | k simulated | k eq. (26) | u_T [N] | m g / k [N] | error |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut ground_pts = Vec::new();
    for r in [0.6, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0, 8.0] {
        let mut sc = scenario("hover-near-ground.toml");
        sc.trajectory.start_ned_m = [0.0, 0.0, -r * RHO];
        let (s, _) = run(&sc);
        let h = -s.final_position_ned_m[2];
        let k = mean_gain(&s);
        let kf = ground_effect_gain(h, RHO);
        let e = WEIGHT_N / kf;
        println!(
            "| {r} | {h:.4} | {:.3} | {k:.4} | {kf:.4} | {:.4} | {e:.4} | {:.3} % |",
            h / RHO,
            s.hover_thrust_n,
            100.0 * (s.hover_thrust_n - e) / e
        );
        ground_pts.push((h / RHO, s.hover_thrust_n / WEIGHT_N));
    }
    println!("\n### Hover thrust under a ceiling at 2.5 m (closed loop, kp_z = 200, kv_z = 30)\n");
    println!("| reference d/rho | held d [m] | held d/rho | k simulated | k eq. (27) x k_ge | u_T [N] | m g / k [N] | error |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut ceiling_pts = Vec::new();
    for r in [0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0] {
        let mut sc = scenario("hover-near-ceiling.toml");
        sc.controller.kp[2] = 200.0;
        sc.controller.kv[2] = 30.0;
        sc.trajectory.start_ned_m = [0.0, 0.0, -2.5 + r * RHO];
        let (s, _) = run(&sc);
        let d = s.final_position_ned_m[2] + 2.5;
        let k = mean_gain(&s);
        let kf =
            ceiling_effect_gain(d, RHO, DEFAULT_CEILING_K1, k2) * ground_effect_gain(2.5 - d, RHO);
        let e = WEIGHT_N / kf;
        println!(
            "| {r} | {d:.4} | {:.3} | {k:.4} | {kf:.4} | {:.4} | {e:.4} | {:.3} % |",
            d / RHO,
            s.hover_thrust_n,
            100.0 * (s.hover_thrust_n - e) / e
        );
        ceiling_pts.push((d / RHO, s.hover_thrust_n / WEIGHT_N));
    }
    let xs: Vec<f64> = (0..=400).map(|i| i as f64 * 0.02).collect();
    plot(
        &img.join("hover_thrust.png"),
        "Steady hover thrust u_T / (m g): closed loop vs 1 / k",
        "distance of the rotor plane / rotor radius",
        "u_T / (m g)",
        &[
            Line {
                label: "ground: 1 / k_ge, eq. (26)".into(),
                points: xs
                    .iter()
                    .map(|x| (*x, 1.0 / ground_effect_gain(x * RHO, RHO)))
                    .collect(),
                color: Some(RED),
                markers: false,
            },
            Line {
                label: "ground: simulated hover".into(),
                points: ground_pts,
                color: Some(RED),
                markers: true,
            },
            Line {
                label: "ceiling: 1 / k_ce, eq. (27)".into(),
                points: xs
                    .iter()
                    .map(|x| {
                        (
                            *x,
                            1.0 / ceiling_effect_gain(x * RHO, RHO, DEFAULT_CEILING_K1, k2),
                        )
                    })
                    .collect(),
                color: Some(BLUE),
                markers: false,
            },
            Line {
                label: "ceiling: simulated hover".into(),
                points: ceiling_pts,
                color: Some(BLUE),
                markers: true,
            },
        ],
    );

    // 3. Moment of the effect against tilt (open loop, hover speeds).
    println!(
        "\n### Moment under a roll perturbation (rotors 0.12 m from the surface, hover speeds)\n"
    );
    println!("| roll [deg] | M_x ground [N m] | M_x ceiling [N m] |");
    println!("|---|---|---|");
    let ground = Environment::ground();
    let ceiling = Environment {
        ceiling_ned_m: Some(-2.5),
        ..Environment::ground()
    };
    let moment = |env: &Environment, z: f64, roll: f64| {
        let mut s = VehicleState::at_rest(Vec3::new(0.0, 0.0, z));
        s.rot_frd_to_ned = rot_from_euler_zyx(roll, 0.0, 0.0);
        let mut p = iris_plant(env.clone(), s);
        p.set_rotor_speeds_rad_s(&hover_speeds());
        p.proximity_wrench().torque_frd_nm.x
    };
    let mut mg = Vec::new();
    let mut mc = Vec::new();
    for i in -20..=20 {
        let deg = i as f64 * 0.5;
        let r = deg.to_radians();
        mg.push((deg, moment(&ground, -RHO, r)));
        mc.push((deg, moment(&ceiling, -2.5 + RHO, r)));
        if i % 4 == 0 {
            println!(
                "| {deg} | {:+.5} | {:+.5} |",
                mg.last().unwrap().1,
                mc.last().unwrap().1
            );
        }
    }
    plot(
        &img.join("tilt_moment.png"),
        "Moment of the effect under a roll tilt (rotors 0.12 m from the surface)",
        "roll angle [deg] (positive: right side down)",
        "M_x [N m] (FRD)",
        &[
            Line {
                label: "near the ground: opposes the tilt (stabilising)".into(),
                points: mg,
                color: Some(RED),
                markers: false,
            },
            Line {
                label: "near a ceiling: follows the tilt (destabilising)".into(),
                points: mc,
                color: Some(BLUE),
                markers: false,
            },
        ],
    );
    // Open-loop tilt history (attitude control off for 0.3 s).
    let tilt_run = |env: &Environment, z: f64| {
        let mut s = VehicleState::at_rest(Vec3::new(0.0, 0.0, z));
        s.rot_frd_to_ned = rot_from_euler_zyx(5f64.to_radians(), 0.0, 0.0);
        let mut p = iris_plant(env.clone(), s);
        let w = hover_speeds();
        p.set_rotor_speeds_rad_s(&w);
        let mut pts = vec![(0.0, 5.0)];
        for k in 1..=300 {
            p.step(&w, 1e-3);
            pts.push((
                k as f64 * 1e-3,
                euler_zyx(&p.state().rot_frd_to_ned).x.to_degrees(),
            ));
        }
        pts
    };
    let far = Environment::default();
    let (g, c, f) = (
        tilt_run(&ground, -RHO),
        tilt_run(&ceiling, -2.5 + RHO),
        tilt_run(&far, -3.0),
    );
    println!(
        "\nOpen loop from 5 deg roll, 0.3 s: ground {:.3} deg, free air {:.3} deg, ceiling {:.3} deg",
        g.last().unwrap().1,
        f.last().unwrap().1,
        c.last().unwrap().1
    );
    plot(
        &img.join("tilt_open_loop.png"),
        "Roll angle with attitude control off (equal hover speeds), from 5 deg",
        "time [s]",
        "roll [deg]",
        &[
            Line {
                label: "ground (rotors 0.12 m up)".into(),
                points: g,
                color: Some(RED),
                markers: false,
            },
            Line {
                label: "free air".into(),
                points: f,
                color: Some(GREEN),
                markers: false,
            },
            Line {
                label: "ceiling (rotors 0.12 m below)".into(),
                points: c,
                color: Some(BLUE),
                markers: false,
            },
        ],
    );

    // 4. Half over a table edge: sweep of the vehicle's position across the edge.
    println!("\n### Across a table edge (table top 0.8 m, rotors 0.12 m above it, hover speeds)\n");
    println!("| x of the centre relative to the edge [m] | k front | k rear | M_y [N m] |");
    println!("|---|---|---|---|");
    let table = BoxSurface {
        min_ned_m: Vec3::new(0.0, -1.0, -0.8),
        max_ned_m: Vec3::new(2.0, 1.0, 0.0),
    };
    let env = Environment {
        ground: true,
        boxes: vec![table],
        ..Environment::default()
    };
    let mut my = Vec::new();
    let mut kf = Vec::new();
    let mut kr = Vec::new();
    for i in -40..=40 {
        let x = i as f64 * 0.01;
        let mut p = iris_plant(env.clone(), VehicleState::at_rest(Vec3::new(x, 0.0, -0.92)));
        p.set_rotor_speeds_rad_s(&hover_speeds());
        let k = p.proximity_gains();
        let m = p.proximity_wrench().torque_frd_nm.y;
        my.push((x, m));
        kf.push((x, k[0] - 1.0));
        kr.push((x, k[1] - 1.0));
        if i % 8 == 0 {
            println!("| {x:+.2} | {:.4} | {:.4} | {m:+.4} |", k[0], k[1]);
        }
    }
    plot(
        &img.join("table_edge_sweep.png"),
        "Across a table edge (vehicle centre at x; the table is at x > 0)",
        "x of the vehicle centre relative to the edge [m]",
        "k - 1 (-) / pitch moment M_y [N m]",
        &[
            Line {
                label: "k - 1, front rotors (1, 3)".into(),
                points: kf,
                color: Some(RED),
                markers: false,
            },
            Line {
                label: "k - 1, rear rotors (2, 4)".into(),
                points: kr,
                color: Some(GREEN),
                markers: false,
            },
            Line {
                label: "M_y (nose up > 0)".into(),
                points: my,
                color: Some(BLUE),
                markers: false,
            },
        ],
    );
    // Closed loop over the edge: pitch and the effect's moment.
    let (s, rec) = run(&scenario("table-edge.toml"));
    let rows: Vec<_> = rec.output_rows().copied().collect();
    let e = s.environment.clone().unwrap();
    println!(
        "\ntable-edge.toml closed loop: M_y mean {:+.4} N m, final pitch {:+.3} deg, final position error {:.4} m, max attitude error {:.4}",
        e.mean_effect_torque_frd_nm[1],
        rows.last().unwrap().euler_rpy_rad[1].to_degrees(),
        s.final_position_error_m,
        s.max_attitude_error
    );
    plot(
        &img.join("table_edge_closed_loop.png"),
        "Hover half over the table edge (table-edge.toml): geometric controller holds",
        "time [s]",
        "pitch [deg] / M_y x 10 [N m] / x error x 100 [m]",
        &[
            Line {
                label: "pitch [deg]".into(),
                points: rows
                    .iter()
                    .map(|r| (r.time_s, r.euler_rpy_rad[1].to_degrees()))
                    .collect(),
                color: Some(RED),
                markers: false,
            },
            Line {
                label: "M_y of the effect x 10 [N m]".into(),
                points: rows
                    .iter()
                    .map(|r| {
                        (
                            r.time_s,
                            10.0 * r.env.unwrap_or_default().effect_torque_frd_nm[1],
                        )
                    })
                    .collect(),
                color: Some(BLUE),
                markers: false,
            },
            Line {
                label: "north position error x 100 [m]".into(),
                points: rows
                    .iter()
                    .map(|r| (r.time_s, 100.0 * r.pos_err_m[0]))
                    .collect(),
                color: Some(GREEN),
                markers: false,
            },
        ],
    );

    // 5. Landing and take-off.
    for name in [
        "takeoff.toml",
        "landing.toml",
        "hover-near-ceiling.toml",
        "beam-above.toml",
    ] {
        let (s, _) = run(&scenario(name));
        let e = s.environment.clone().unwrap();
        println!(
            "{name}: stable {}, final z {:.4} m, final gear height {:?}, on ground {}, hover u_T {:.3} N, mean gains {:?}, mean M {:?}",
            s.stable,
            s.final_position_ned_m[2],
            e.final_gear_height_m,
            e.final_on_ground,
            s.hover_thrust_n,
            e.mean_rotor_thrust_gain,
            e.mean_effect_torque_frd_nm
        );
    }
}
