//! Integration tests: every figure function returns a decodable PNG of the requested size with
//! non-trivial content, and bad input is an error, never a panic. The example figures are
//! written to /tmp/plot-examples/ for visual inspection.

use std::collections::HashSet;
use std::f64::consts::PI;

use wakegait_plot::*;

struct Decoded {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
}

impl Decoded {
    fn px(&self, i: usize, j: usize) -> [u8; 3] {
        let k = 3 * (j * self.w + i);
        [self.rgb[k], self.rgb[k + 1], self.rgb[k + 2]]
    }

    fn distinct_colors(&self) -> usize {
        self.rgb
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect::<HashSet<_>>()
            .len()
    }

    fn count(&self, pred: impl Fn([u8; 3]) -> bool) -> usize {
        self.rgb
            .chunks_exact(3)
            .filter(|c| pred([c[0], c[1], c[2]]))
            .count()
    }
}

fn decode(png_bytes: &[u8]) -> Decoded {
    let mut dec = png::Decoder::new(std::io::Cursor::new(png_bytes))
        .read_info()
        .expect("PNG header");
    let mut buf = vec![0; dec.output_buffer_size().expect("size")];
    let info = dec.next_frame(&mut buf).expect("PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    Decoded {
        w: info.width as usize,
        h: info.height as usize,
        rgb: buf,
    }
}

fn save(name: &str, bytes: &[u8]) {
    let dir = std::path::Path::new("/tmp/plot-examples");
    if std::fs::create_dir_all(dir).is_ok() {
        let _ = std::fs::write(dir.join(name), bytes);
    }
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| a + (b - a) * k as f64 / (n - 1) as f64)
        .collect()
}

fn cycle_chart() -> LineChart {
    let t = linspace(0.0, 1.0, 201);
    let lift: Vec<f64> = t
        .iter()
        .map(|&t| 0.8 + 1.6 * (2.0 * PI * t).sin() + 0.3 * (4.0 * PI * t).cos())
        .collect();
    let lift_qs: Vec<f64> = t
        .iter()
        .map(|&t| 0.7 + 1.3 * (2.0 * PI * t).sin())
        .collect();
    let thrust: Vec<f64> = t
        .iter()
        .map(|&t| 0.12 + 0.35 * (4.0 * PI * t - 0.6).sin())
        .collect();
    let mean_l = lift.iter().sum::<f64>() / lift.len() as f64;
    LineChart {
        title: "Forces over one wingbeat (f = 8 Hz, St = 0.3)".into(),
        width: 1200,
        height: 800,
        panels: vec![
            Panel {
                y_label: "lift L [N]".into(),
                series: vec![
                    Series::new("unsteady (Wagner)", t.clone(), lift),
                    Series {
                        dashed: true,
                        ..Series::new("quasi-steady", t.clone(), lift_qs)
                    },
                ],
                hlines: vec![(mean_l, format!("mean {mean_l:.2} N"))],
                shade: vec![(0.0, 0.5)],
                shade_label: "downstroke".into(),
                ..Default::default()
            },
            Panel {
                x_label: "t/T [–]".into(),
                y_label: "thrust T [N]".into(),
                series: vec![Series {
                    color: Some([213, 94, 0]),
                    ..Series::new("thrust", t, thrust)
                }],
                hlines: vec![(0.0, String::new())],
                shade: vec![(0.0, 0.5)],
                ..Default::default()
            },
        ],
        ..Default::default()
    }
}

#[test]
fn line_chart_is_a_valid_png_with_series_colour() {
    let chart = cycle_chart();
    let bytes = line_chart(&chart).expect("line chart");
    save("line_chart.png", &bytes);
    let img = decode(&bytes);
    assert_eq!((img.w, img.h), (1200, 800));
    assert!(img.distinct_colors() > 50);
    // The default first series colour (Okabe–Ito blue) and the explicit vermillion appear.
    assert!(img.count(|c| c == [0, 114, 178]) > 300);
    assert!(img.count(|c| c == [213, 94, 0]) > 300);
}

fn rms_map() -> HeatMap {
    let x = linspace(2.0, 12.0, 21); // flapping frequency
    let y = linspace(10.0, 60.0, 16); // amplitude
    let mut values = Vec::new();
    for &a in &y {
        for &f in &x {
            let v = 0.02 + 0.5 * ((f - 7.3) / 4.0).powi(2) + 0.3 * ((a - 38.0) / 20.0).powi(2);
            values.push(if f * a > 560.0 { f64::NAN } else { v });
        }
    }
    HeatMap {
        title: "Design search: RMS lift error".into(),
        x_label: "flapping frequency f [Hz]".into(),
        y_label: "stroke amplitude Φ [deg]".into(),
        colorbar_label: "RMS lift error [N]".into(),
        x,
        y,
        values,
        marker: Some((7.3, 38.0, "optimum".into())),
        log_scale: true,
        ..Default::default()
    }
}

#[test]
fn heat_map_is_a_valid_png() {
    let bytes = heat_map(&rms_map()).expect("heat map");
    save("heat_map.png", &bytes);
    let img = decode(&bytes);
    assert_eq!((img.w, img.h), (1000, 800));
    assert!(img.distinct_colors() > 100);
}

/// A counter-rotating vortex pair (tip vortices) in the y–z plane at phase `phase`.
fn wake_section(phase: f64, title: &str) -> SectionPlot {
    let y = linspace(-0.3, 0.3, 121);
    let z = linspace(-0.2, 0.2, 81);
    let zc = 0.08 * (2.0 * PI * phase).cos();
    let gamma = 0.05 * (1.0 + 0.3 * (2.0 * PI * phase).sin());
    let rc = 0.025f64;
    let cores = [(-0.18, zc, gamma), (0.18, zc, -gamma)];
    let mut values = Vec::new();
    for &zz in &z {
        for &yy in &y {
            let mut w = 0.0;
            for &(yc, zc, g) in &cores {
                let r2: f64 = (yy - yc).powi(2) + (zz - zc).powi(2);
                w += g / (PI * rc * rc) * (-r2 / (rc * rc)).exp();
            }
            values.push(w);
        }
    }
    let mut arrows = Vec::new();
    for &zz in linspace(-0.18, 0.18, 10).iter() {
        for &yy in linspace(-0.28, 0.28, 15).iter() {
            let mut v = [0.0, 0.0];
            for &(yc, zc, g) in &cores {
                let (dy, dz): (f64, f64) = (yy - yc, zz - zc);
                let r2 = dy * dy + dz * dz;
                let f = g / (2.0 * PI * r2) * (1.0 - (-r2 / (rc * rc)).exp());
                v[0] += -f * dz;
                v[1] += f * dy;
            }
            arrows.push(([yy, zz], v));
        }
    }
    let wing: Vec<[f64; 2]> = linspace(-0.15, 0.15, 31)
        .iter()
        .map(|&s| [s, zc * (s / 0.15).powi(2) * 0.6])
        .collect();
    SectionPlot {
        title: title.into(),
        x_label: "y [m]".into(),
        y_label: "z [m]".into(),
        colorbar_label: "ωₓ [1/s]".into(),
        x: y,
        y: z,
        values,
        arrows,
        arrow_unit: "m/s".into(),
        overlays: vec![Overlay {
            points: wing,
            width_px: 3.0,
            ..Default::default()
        }],
        ..Default::default()
    }
}

#[test]
fn section_plot_is_a_valid_png() {
    let s = wake_section(0.1, "Wake section x = 0.4 m, t/T = 0.1");
    let bytes = section_plot(&s).expect("section");
    save("section.png", &bytes);
    let img = decode(&bytes);
    assert_eq!((img.w, img.h), (900, 700));
    assert!(img.distinct_colors() > 100);
}

#[test]
fn sections_figure_is_a_valid_png() {
    let panels: Vec<SectionPlot> = [0.0, 0.25, 0.5]
        .iter()
        .map(|&p| SectionPlot {
            width: 600,
            height: 500,
            ..wake_section(p, &format!("t/T = {p:.2}"))
        })
        .collect();
    let bytes = sections_figure(&panels, "Streamwise vorticity at x = 0.4 m").expect("figure");
    save("sections.png", &bytes);
    let img = decode(&bytes);
    assert_eq!((img.w, img.h), (1800, 500));
    assert!(img.distinct_colors() > 100);
}

/// A UV sphere of radius `r` at `c` (welded, outward counter-clockwise triangles).
fn sphere(c: [f64; 3], r: f64, color: [u8; 3]) -> SceneMesh {
    let (nu, nv) = (48usize, 24usize);
    let mut vertices = Vec::new();
    for j in 0..=nv {
        let th = PI * j as f64 / nv as f64;
        for i in 0..nu {
            let ph = 2.0 * PI * i as f64 / nu as f64;
            vertices.push([
                c[0] + r * th.sin() * ph.cos(),
                c[1] + r * th.sin() * ph.sin(),
                c[2] + r * th.cos(),
            ]);
        }
    }
    let mut triangles = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let a = (j * nu + i) as u32;
            let b = (j * nu + (i + 1) % nu) as u32;
            let c2 = a + nu as u32;
            let d = b + nu as u32;
            triangles.push([a, c2, d]);
            triangles.push([a, d, b]);
        }
    }
    SceneMesh {
        vertices,
        triangles,
        color: MeshColor::Uniform(color),
        ..Default::default()
    }
}

fn front_camera(distance: f64) -> Camera {
    Camera {
        azimuth_deg: 0.0,
        elevation_deg: 0.0,
        distance,
        ..Default::default()
    }
}

fn is_reddish(c: [u8; 3]) -> bool {
    c[0] > 100 && c[0] as u32 > 2 * c[1] as u32 && c[0] as u32 > 2 * c[2] as u32
}

fn is_bluish(c: [u8; 3]) -> bool {
    c[2] > 100 && c[2] as u32 > 2 * c[0] as u32
}

#[test]
fn scene_red_sphere_in_the_centre_white_corners() {
    let scene = Scene {
        width: 400,
        height: 300,
        camera: front_camera(5.0),
        meshes: vec![sphere([0.0; 3], 0.8, [220, 30, 30])],
        axes_triad: false,
        ..Default::default()
    };
    let img = decode(&render_scene(&scene).expect("scene"));
    assert_eq!((img.w, img.h), (400, 300));
    assert!(
        is_reddish(img.px(200, 150)),
        "centre {:?}",
        img.px(200, 150)
    );
    for (i, j) in [(0, 0), (399, 0), (0, 299), (399, 299)] {
        assert_eq!(img.px(i, j), [255, 255, 255]);
    }
    assert!(img.distinct_colors() > 30, "shading should vary");
}

#[test]
fn scene_z_buffer_hides_the_mesh_behind() {
    // Camera on +x looking along −x: the red sphere at x = 1 is in front of the blue one at
    // x = −1, whatever the mesh order.
    for order in [false, true] {
        let front = sphere([1.0, 0.0, 0.0], 0.6, [220, 30, 30]);
        let back = sphere([-1.0, 0.0, 0.0], 0.9, [30, 30, 220]);
        let meshes = if order {
            vec![front, back]
        } else {
            vec![back, front]
        };
        let scene = Scene {
            width: 300,
            height: 300,
            camera: front_camera(6.0),
            meshes,
            axes_triad: false,
            ..Default::default()
        };
        let img = decode(&render_scene(&scene).expect("scene"));
        assert!(
            is_reddish(img.px(150, 150)),
            "order {order}: {:?}",
            img.px(150, 150)
        );
        // The larger blue sphere still shows around the red one.
        assert!(img.count(is_bluish) > 500);
    }
}

#[test]
fn scene_translucent_mesh_lets_the_back_show_through() {
    let mut veil = sphere([1.0, 0.0, 0.0], 0.6, [220, 30, 30]);
    veil.opacity = 0.4;
    let scene = Scene {
        width: 300,
        height: 300,
        camera: front_camera(6.0),
        meshes: vec![veil, sphere([-1.0, 0.0, 0.0], 0.9, [30, 30, 220])],
        axes_triad: false,
        ..Default::default()
    };
    let img = decode(&render_scene(&scene).expect("scene"));
    let c = img.px(150, 150);
    assert!(
        c[0] > 60 && c[2] > 60,
        "blend of red over blue expected, got {c:?}"
    );
}

/// A tube of radius `r` around the polyline `path`.
fn tube(path: &[[f64; 3]], r: f64, color: [u8; 3]) -> SceneMesh {
    let n = 16usize;
    let mut vertices = Vec::new();
    for k in 0..path.len() {
        let a = path[k.saturating_sub(1)];
        let b = path[(k + 1).min(path.len() - 1)];
        let t = norm3(sub3(b, a));
        let mut u = cross3(t, [0.0, 0.0, 1.0]);
        if dot3(u, u) < 1e-12 {
            u = cross3(t, [0.0, 1.0, 0.0]);
        }
        let u = norm3(u);
        let v = cross3(t, u);
        for i in 0..n {
            let ph = 2.0 * PI * i as f64 / n as f64;
            let p = path[k];
            vertices.push([
                p[0] + r * (ph.cos() * u[0] + ph.sin() * v[0]),
                p[1] + r * (ph.cos() * u[1] + ph.sin() * v[1]),
                p[2] + r * (ph.cos() * u[2] + ph.sin() * v[2]),
            ]);
        }
    }
    let mut triangles = Vec::new();
    for k in 0..path.len() - 1 {
        for i in 0..n {
            let a = (k * n + i) as u32;
            let b = (k * n + (i + 1) % n) as u32;
            triangles.push([a, b, b + n as u32]);
            triangles.push([a, b + n as u32, a + n as u32]);
        }
    }
    SceneMesh {
        vertices,
        triangles,
        color: MeshColor::Uniform(color),
        ..Default::default()
    }
}

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm3(a: [f64; 3]) -> [f64; 3] {
    let n = dot3(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Grid surface `f(s, t)` for s, t in [0, 1] with `ns × nt` cells and a scalar per vertex.
fn grid_surface(
    ns: usize,
    nt: usize,
    f: impl Fn(f64, f64) -> ([f64; 3], f64),
) -> (Vec<[f64; 3]>, Vec<f64>, Vec<[u32; 3]>) {
    let mut v = Vec::new();
    let mut s = Vec::new();
    for j in 0..=nt {
        for i in 0..=ns {
            let (p, val) = f(i as f64 / ns as f64, j as f64 / nt as f64);
            v.push(p);
            s.push(val);
        }
    }
    let mut t = Vec::new();
    let row = ns as u32 + 1;
    for j in 0..nt as u32 {
        for i in 0..ns as u32 {
            let a = j * row + i;
            t.push([a, a + 1, a + row + 1]);
            t.push([a, a + row + 1, a + row]);
        }
    }
    (v, s, t)
}

/// A flapping wing (span 2b = 1 m) with elliptic circulation, its wake sheet coloured by the
/// shed circulation and two tip-vortex tubes.
fn wake_scene() -> Scene {
    let b = 0.5;
    let g0 = 0.12;
    let flap = |y: f64, x: f64| 0.12 * (y / b).powi(2) * (2.0 * PI * (-x) / 1.2).cos();
    let (wv, ws, wt) = grid_surface(40, 6, |s, t| {
        let y = -b + 2.0 * b * s;
        let chord = 0.16 * (1.0 - 0.5 * (y / b).abs());
        let x = 0.04 - t * chord;
        (
            [x, y, flap(y, 0.0)],
            g0 * (1.0 - (y / b).powi(2)).max(0.0).sqrt(),
        )
    });
    let wing = SceneMesh {
        vertices: wv,
        triangles: wt,
        color: MeshColor::PerVertexScalar {
            values: ws,
            min: 0.0,
            max: g0,
            colormap: Colormap::Viridis,
        },
        ..Default::default()
    };
    let (sv, ss, st) = grid_surface(40, 60, |s, t| {
        let y = -b + 2.0 * b * s;
        let te = 0.04 - 0.16 * (1.0 - 0.5 * (y / b).abs());
        let x = te - (1.6 + te + 0.12) * t;
        let shed = -g0 * (y / b) / (1.0 - (y / b).powi(2)).max(0.05).sqrt() * 0.2;
        ([x, y, flap(y, x)], shed)
    });
    let sheet = SceneMesh {
        vertices: sv,
        triangles: st,
        color: MeshColor::PerVertexScalar {
            values: ss,
            min: -0.05,
            max: 0.05,
            colormap: Colormap::RdBu,
        },
        opacity: 0.55,
        ..Default::default()
    };
    let tip = |side: f64| -> Vec<[f64; 3]> {
        linspace(-0.04, -1.68, 80)
            .iter()
            .map(|&x| [x, side * (b - 0.04), flap(b, x) * 0.95])
            .collect()
    };
    let mut meshes = vec![wing, sheet];
    meshes.push(tube(&tip(1.0), 0.025, [215, 40, 40]));
    meshes.push(tube(&tip(-1.0), 0.025, [40, 80, 215]));
    let le: Vec<[f64; 3]> = linspace(-b, b, 41)
        .iter()
        .map(|&y| [0.04, y, flap(y, 0.0)])
        .collect();
    let mut scene = Scene {
        title: "Wake of a flapping wing, t/T = 0.25".into(),
        meshes,
        polylines: vec![Polyline {
            points: le,
            color: [20, 20, 20],
            width_px: 2.5,
        }],
        colorbar: Some(ColorbarSpec {
            label: "Γ [m²/s]".into(),
            min: 0.0,
            max: g0,
            colormap: Colormap::Viridis,
        }),
        legend: vec![
            ([215, 40, 40], "ωₓ = +40 1/s".into()),
            ([40, 80, 215], "ωₓ = −40 1/s".into()),
        ],
        ..Default::default()
    };
    scene.fit_camera(-140.0, 28.0);
    scene
}

#[test]
fn scene_wake_example_renders() {
    let scene = wake_scene();
    let bytes = render_scene(&scene).expect("scene");
    save("scene_wake.png", &bytes);
    let img = decode(&bytes);
    assert_eq!((img.w, img.h), (1200, 900));
    assert!(img.distinct_colors() > 1000);
    assert_eq!(img.px(1199, 0), [255, 255, 255]);
    let ortho = Scene {
        camera: Camera {
            orthographic: true,
            azimuth_deg: 90.0,
            elevation_deg: 90.0,
            ..scene.camera
        },
        title: "Top view (orthographic)".into(),
        ..scene
    };
    let bytes = render_scene(&ortho).expect("ortho scene");
    save("scene_wake_top.png", &bytes);
}

#[test]
fn line_chart_span_circulation_at_several_phases() {
    let s = linspace(0.0, 0.5, 101);
    let series = [0.0, 0.25, 0.5, 0.75]
        .iter()
        .map(|&p: &f64| {
            let g: Vec<f64> = s
                .iter()
                .map(|&y| {
                    0.12 * (0.55 + 0.45 * (2.0 * PI * p).cos())
                        * (1.0 - (y / 0.5).powi(2)).max(0.0).sqrt()
                        * (1.0 + 0.3 * p * y)
                })
                .collect();
            Series {
                color: Some(Colormap::Viridis.map(p / 0.9)),
                ..Series::new(format!("t/T = {p:.2}"), s.clone(), g)
            }
        })
        .collect();
    let chart = LineChart {
        title: "Spanwise circulation".into(),
        width: 900,
        height: 560,
        panels: vec![Panel {
            x_label: "span position s [m]".into(),
            y_label: "Γ [m²/s]".into(),
            series,
            ..Default::default()
        }],
        ..Default::default()
    };
    let bytes = line_chart(&chart).expect("Γ chart");
    save("line_gamma.png", &bytes);
    let img = decode(&bytes);
    assert_eq!((img.w, img.h), (900, 560));
    let c0 = Colormap::Viridis.map(0.0);
    assert!(img.count(|c| c == c0) > 100, "first series colour missing");
}

#[test]
fn compose_grid_tiles_three_figures_with_captions() {
    let wing = |sweep: f64| -> Vec<u8> {
        let t = linspace(0.0, 1.0, 101);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| (2.0 * PI * t).sin() * (1.0 + sweep))
            .collect();
        line_chart(&LineChart {
            width: 600,
            height: 400,
            panels: vec![Panel {
                x_label: "t/T [–]".into(),
                y_label: "lift [N]".into(),
                series: vec![Series::new("lift", t, y)],
                ..Default::default()
            }],
            ..Default::default()
        })
        .expect("tile")
    };
    let images = vec![wing(0.0), wing(0.3), wing(0.6)];
    let titles: Vec<String> = ["(a) rigid wing", "(b) flexible wing", "(c) morphing wing"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let bytes = compose_grid(&images, 3, &titles, "Three-wing comparison").expect("compose");
    save("compose.png", &bytes);
    let img = decode(&bytes);
    assert!(img.w > 1800 && img.h > 400, "size {}×{}", img.w, img.h);
    assert!(img.count(|c| c == [0, 114, 178]) > 300);
    // Two columns: two rows, the second row has one tile.
    let bytes = compose_grid(&images, 2, &[], "").expect("compose 2 columns");
    let img2 = decode(&bytes);
    assert!(img2.w < img.w && img2.h > 800);
}

#[test]
fn compose_grid_accepts_rgba_and_grey_inputs() {
    let mut rgba = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut rgba, 80, 70);
        enc.set_color(png::ColorType::Rgba);
        let mut w = enc.write_header().unwrap();
        let data: Vec<u8> = (0..80 * 70)
            .flat_map(|k| [255, 0, 0, if k % 2 == 0 { 255 } else { 0 }])
            .collect();
        w.write_image_data(&data).unwrap();
    }
    let mut grey = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut grey, 100, 64);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&vec![0u8; 2 * 100 * 64]).unwrap();
    }
    let img = decode(&compose_grid(&[rgba, grey], 2, &[], "").expect("compose"));
    assert!(img.count(|c| c == [255, 0, 0]) > 2000);
    assert!(img.count(|c| c == [0, 0, 0]) > 5000);
}

// ---------------------------------------------------------------- bad input: errors, no panics

fn one_panel(series: Vec<Series>) -> LineChart {
    LineChart {
        panels: vec![Panel {
            series,
            ..Default::default()
        }],
        ..Default::default()
    }
}

#[test]
fn line_chart_rejects_bad_input() {
    let ok = Series::new("a", vec![0.0, 1.0], vec![0.0, 1.0]);
    assert!(line_chart(&one_panel(vec![ok.clone()])).is_ok());
    let cases: Vec<(&str, LineChart)> = vec![
        ("no panels", LineChart::default()),
        ("no series", one_panel(vec![])),
        (
            "mismatched",
            one_panel(vec![Series::new("a", vec![0.0, 1.0], vec![0.0])]),
        ),
        (
            "empty series",
            one_panel(vec![Series::new("a", vec![], vec![])]),
        ),
        (
            "all NaN",
            one_panel(vec![Series::new("a", vec![f64::NAN; 3], vec![1.0; 3])]),
        ),
        (
            "NaN x range",
            LineChart {
                panels: vec![Panel {
                    series: vec![ok.clone()],
                    x_range: Some((f64::NAN, 1.0)),
                    ..Default::default()
                }],
                ..Default::default()
            },
        ),
        (
            "reversed y range",
            LineChart {
                panels: vec![Panel {
                    series: vec![ok.clone()],
                    y_range: Some((1.0, 0.0)),
                    ..Default::default()
                }],
                ..Default::default()
            },
        ),
        (
            "infinite hline",
            LineChart {
                panels: vec![Panel {
                    series: vec![ok.clone()],
                    hlines: vec![(f64::INFINITY, "x".into())],
                    ..Default::default()
                }],
                ..Default::default()
            },
        ),
        (
            "huge data span",
            one_panel(vec![Series::new(
                "a",
                vec![0.0, 1.0],
                vec![-f64::MAX, f64::MAX],
            )]),
        ),
        (
            "zero size",
            LineChart {
                width: 0,
                ..one_panel(vec![ok.clone()])
            },
        ),
        (
            "too many panels for the height",
            LineChart {
                height: 100,
                panels: vec![
                    Panel {
                        series: vec![ok.clone()],
                        ..Default::default()
                    };
                    5
                ],
                ..Default::default()
            },
        ),
    ];
    for (name, chart) in cases {
        assert!(line_chart(&chart).is_err(), "{name} should be an error");
    }
}

#[test]
fn line_chart_survives_odd_but_valid_data() {
    // A single point, NaN gaps, a constant series and a tiny range must all render.
    for s in [
        Series::new("point", vec![1.0], vec![2.0]),
        Series::new(
            "gaps",
            vec![0.0, 1.0, f64::NAN, 3.0, 4.0],
            vec![1.0, 2.0, 3.0, f64::NAN, 5.0],
        ),
        Series::new("flat", vec![0.0, 1.0, 2.0], vec![3.0; 3]),
        Series::new("tiny", vec![1e9, 1e9 + 1e-6], vec![1e-12, 2e-12]),
    ] {
        let bytes =
            line_chart(&one_panel(vec![s.clone()])).unwrap_or_else(|e| panic!("{}: {e}", s.label));
        let img = decode(&bytes);
        assert_eq!((img.w, img.h), (1200, 800));
    }
}

#[test]
fn heat_map_rejects_bad_input() {
    let base = HeatMap {
        x: vec![0.0, 1.0],
        y: vec![0.0, 1.0, 2.0],
        values: vec![1.0; 6],
        ..Default::default()
    };
    assert!(heat_map(&base).is_ok());
    let cases = vec![
        (
            "wrong length",
            HeatMap {
                values: vec![1.0; 5],
                ..base.clone()
            },
        ),
        (
            "empty x",
            HeatMap {
                x: vec![],
                values: vec![],
                ..base.clone()
            },
        ),
        (
            "x not increasing",
            HeatMap {
                x: vec![1.0, 0.0],
                ..base.clone()
            },
        ),
        (
            "NaN centre",
            HeatMap {
                y: vec![0.0, f64::NAN, 2.0],
                ..base.clone()
            },
        ),
        (
            "all NaN",
            HeatMap {
                values: vec![f64::NAN; 6],
                ..base.clone()
            },
        ),
        (
            "infinite value",
            HeatMap {
                values: vec![1.0, 2.0, f64::INFINITY, 1.0, 1.0, 1.0],
                ..base.clone()
            },
        ),
        (
            "log of zero",
            HeatMap {
                log_scale: true,
                values: vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
                ..base.clone()
            },
        ),
        (
            "NaN range",
            HeatMap {
                value_range: Some((0.0, f64::NAN)),
                ..base.clone()
            },
        ),
        (
            "NaN marker",
            HeatMap {
                marker: Some((f64::NAN, 0.0, "m".into())),
                ..base.clone()
            },
        ),
        (
            "too small",
            HeatMap {
                width: 10,
                ..base.clone()
            },
        ),
    ];
    for (name, hm) in cases {
        assert!(heat_map(&hm).is_err(), "{name} should be an error");
    }
}

#[test]
fn section_plots_reject_bad_input() {
    let base = SectionPlot {
        x: vec![0.0, 1.0],
        y: vec![0.0, 1.0],
        values: vec![-1.0, 0.0, 0.5, 1.0],
        ..Default::default()
    };
    assert!(section_plot(&base).is_ok());
    let cases = vec![
        (
            "wrong length",
            SectionPlot {
                values: vec![0.0; 3],
                ..base.clone()
            },
        ),
        (
            "one node",
            SectionPlot {
                x: vec![0.0],
                values: vec![0.0; 2],
                ..base.clone()
            },
        ),
        (
            "all NaN",
            SectionPlot {
                values: vec![f64::NAN; 4],
                ..base.clone()
            },
        ),
        (
            "NaN arrow",
            SectionPlot {
                arrows: vec![([0.5, 0.5], [f64::NAN, 0.0])],
                ..base.clone()
            },
        ),
        (
            "negative limit",
            SectionPlot {
                limit: Some(-1.0),
                ..base.clone()
            },
        ),
        (
            "zero arrow scale",
            SectionPlot {
                arrow_scale: Some(0.0),
                ..base.clone()
            },
        ),
        (
            "short overlay",
            SectionPlot {
                overlays: vec![Overlay {
                    points: vec![[0.0, 0.0]],
                    ..Default::default()
                }],
                ..base.clone()
            },
        ),
    ];
    for (name, s) in &cases {
        assert!(section_plot(s).is_err(), "{name} should be an error");
    }
    assert!(sections_figure(&[], "t").is_err());
    let err = sections_figure(&[base.clone(), cases[0].1.clone()], "t").unwrap_err();
    assert!(err.to_string().contains("sections[1]"), "{err}");
    // All-zero field and zero arrows: legal, must not divide by zero.
    let zero = SectionPlot {
        values: vec![0.0; 4],
        arrows: vec![([0.5, 0.5], [0.0, 0.0])],
        ..base
    };
    decode(&section_plot(&zero).expect("zero field"));
}

#[test]
fn render_scene_rejects_bad_input() {
    let good = Scene {
        width: 200,
        height: 150,
        meshes: vec![sphere([0.0; 3], 1.0, [200, 0, 0])],
        ..Default::default()
    };
    assert!(render_scene(&good).is_ok());
    let mut bad_index = good.clone();
    bad_index.meshes[0].triangles.push([0, 1, 99_999]);
    let mut nan_vertex = good.clone();
    nan_vertex.meshes[0].vertices[3] = [f64::NAN, 0.0, 0.0];
    let mut scalars = good.clone();
    scalars.meshes[0].color = MeshColor::PerVertexScalar {
        values: vec![0.0; 3],
        min: 0.0,
        max: 1.0,
        colormap: Colormap::Viridis,
    };
    let mut opacity = good.clone();
    opacity.meshes[0].opacity = 0.0;
    let cases = vec![
        ("bad index", bad_index),
        ("NaN vertex", nan_vertex),
        ("scalar length", scalars),
        ("opacity 0", opacity),
        (
            "distance 0",
            Scene {
                camera: Camera {
                    distance: 0.0,
                    ..good.camera
                },
                ..good.clone()
            },
        ),
        (
            "NaN azimuth",
            Scene {
                camera: Camera {
                    azimuth_deg: f64::NAN,
                    ..good.camera
                },
                ..good.clone()
            },
        ),
        (
            "fov 180",
            Scene {
                camera: Camera {
                    fov_deg: 180.0,
                    ..good.camera
                },
                ..good.clone()
            },
        ),
        (
            "supersample 0",
            Scene {
                supersample: 0,
                ..good.clone()
            },
        ),
        (
            "short polyline",
            Scene {
                polylines: vec![Polyline {
                    points: vec![[0.0; 3]],
                    color: [0, 0, 0],
                    width_px: 1.0,
                }],
                ..good.clone()
            },
        ),
        (
            "colour bar range",
            Scene {
                colorbar: Some(ColorbarSpec {
                    label: "Γ".into(),
                    min: 1.0,
                    max: 1.0,
                    colormap: Colormap::Viridis,
                }),
                ..good.clone()
            },
        ),
    ];
    for (name, s) in cases {
        assert!(render_scene(&s).is_err(), "{name} should be an error");
    }
}

#[test]
fn render_scene_survives_camera_inside_and_degenerate_geometry() {
    // Eye inside the sphere (near-plane clipping), straight-down view, degenerate triangles.
    let mut s = sphere([0.0; 3], 2.0, [200, 0, 0]);
    s.triangles.push([0, 0, 0]);
    for cam in [
        Camera {
            distance: 0.5,
            ..Default::default()
        },
        Camera {
            elevation_deg: 90.0,
            ..Default::default()
        },
        Camera {
            elevation_deg: -90.0,
            orthographic: true,
            ..Default::default()
        },
    ] {
        let scene = Scene {
            width: 160,
            height: 120,
            camera: cam,
            meshes: vec![s.clone()],
            polylines: vec![Polyline {
                points: vec![[-3.0, 0.0, 0.0], [3.0, 0.0, 0.0]],
                color: [0, 0, 0],
                width_px: 2.0,
            }],
            ..Default::default()
        };
        let img = decode(&render_scene(&scene).expect("scene"));
        assert_eq!((img.w, img.h), (160, 120));
    }
    // An empty scene is just the background and furniture.
    let empty = Scene {
        width: 100,
        height: 100,
        ..Default::default()
    };
    decode(&render_scene(&empty).expect("empty scene"));
}

#[test]
fn compose_grid_rejects_bad_input() {
    let tile = line_chart(&one_panel(vec![Series::new(
        "a",
        vec![0.0, 1.0],
        vec![0.0, 1.0],
    )]))
    .unwrap();
    assert!(compose_grid(&[], 1, &[], "").is_err());
    assert!(compose_grid(std::slice::from_ref(&tile), 0, &[], "").is_err());
    assert!(
        compose_grid(
            std::slice::from_ref(&tile),
            1,
            &["a".into(), "b".into()],
            ""
        )
        .is_err()
    );
    let err = compose_grid(&[tile.clone(), b"not a png".to_vec()], 2, &[], "").unwrap_err();
    assert!(matches!(err, PlotError::Decode { index: 1, .. }), "{err}");
    let truncated = tile[..tile.len() / 2].to_vec();
    assert!(compose_grid(&[truncated], 1, &[], "").is_err());
}

#[test]
fn heat_map_single_cell_linear_scale_renders() {
    let hm = HeatMap {
        x: vec![3.0],
        y: vec![1.0, 2.0],
        values: vec![0.5, 0.5],
        colormap: Colormap::Coolwarm,
        width: 400,
        height: 300,
        ..Default::default()
    };
    let img = decode(&heat_map(&hm).expect("single column"));
    assert_eq!((img.w, img.h), (400, 300));
}

#[test]
fn rendering_is_deterministic() {
    let a = render_scene(&wake_scene()).unwrap();
    let b = render_scene(&wake_scene()).unwrap();
    assert!(a == b, "same scene, different bytes");
    assert!(line_chart(&cycle_chart()).unwrap() == line_chart(&cycle_chart()).unwrap());
}

#[test]
fn scene_does_not_depend_on_the_thread_count() {
    // The rasterizer replays its operations on image bands in parallel; every pixel sees the
    // same operations in the same order, so 1 thread and the default pool give the same bytes
    // (the wake example has translucent and opaque meshes and polylines).
    let scene = wake_scene();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let serial = one.install(|| render_scene(&scene).expect("scene"));
    let parallel = render_scene(&scene).expect("scene");
    assert!(serial == parallel, "images differ between thread counts");
}
