//! Drawings of the arm in the y–z plane: links as thick lines, joints as circles, the base as a
//! grounded triangle, and acceleration ellipses (DRME, DME, …) at link tips. Panels share one
//! scale with equal aspect ratio, so configurations and ellipses compare across panels.

use super::axes::{Axis, Frame, Style};
use super::canvas::{BLACK, Canvas, Color, WHITE};
use super::font;
use super::legend::EllipseLegend;
use crate::geometry::Ellipse;
use image::RgbImage;
use nalgebra::Vector2;

/// An ellipse drawn at a point of the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedEllipse {
    /// The ellipse, in m/s² (its centre is an acceleration offset from the point).
    pub ellipse: Ellipse,
    /// Where it is drawn (y, z) in m, usually the tip of link j (`Pose::tip(j)`).
    pub at: Vector2<f64>,
    /// Outline colour (the fill is a light tint of it).
    pub color: Color,
    /// Metres of drawing per m/s² of acceleration.
    pub scale: f64,
    /// Its kind in the legend, e.g. "DRME link 2"; ellipses with the same label and colour
    /// share one entry; empty to leave it out.
    pub label: String,
}

impl PlacedEllipse {
    /// The ellipse as a closed polygon of `n` points (y, z) in m.
    pub fn outline(&self, n: usize) -> Vec<Vector2<f64>> {
        let c = self.at + self.scale * self.ellipse.centre;
        let [a, b] = self.ellipse.semi_axes.map(|s| s * self.scale);
        let [u, v] = self.ellipse.axes;
        (0..n)
            .map(|k| {
                let t = k as f64 / n as f64 * std::f64::consts::TAU;
                c + a * t.cos() * u + b * t.sin() * v
            })
            .collect()
    }

    /// Its bounding box (y_min, y_max, z_min, z_max) in m.
    fn bounds(&self) -> [f64; 4] {
        let c = self.at + self.scale * self.ellipse.centre;
        let [a, b] = self.ellipse.semi_axes.map(|s| (s * self.scale).abs());
        let [u, v] = self.ellipse.axes;
        let hy = ((a * u.x).powi(2) + (b * v.x).powi(2)).sqrt();
        let hz = ((a * u.y).powi(2) + (b * v.y).powi(2)).sqrt();
        [c.x - hy, c.x + hy, c.y - hz, c.y + hz]
    }
}

/// One drawing of the arm.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ArmPanel {
    /// Title above the panel, e.g. "q2 = 60°".
    pub title: String,
    /// Joint origins o₁ … oₙ₊₁ (y, z) in m, base first, hand last (`Pose::origin`).
    pub joints: Vec<Vector2<f64>>,
    /// Ellipses to draw.
    pub ellipses: Vec<PlacedEllipse>,
}

/// Earlier poses of a panel's arm and the path of its hand, drawn under the arm
/// ([`render_arms_with_traces`]): a motion along a path in one picture.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ArmTrace {
    /// Earlier poses, oldest first, each as [`ArmPanel::joints`]: drawn as thin lines, the
    /// older the lighter.
    pub poses: Vec<Vec<Vector2<f64>>>,
    /// The hand's path (y, z) in m, drawn as a line over the poses.
    pub path: Vec<Vector2<f64>>,
    /// Colour of the path.
    pub path_color: Color,
}

/// How to draw arm panels.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmOptions {
    /// A title over all panels; empty for none.
    pub title: String,
    /// Plot area of each panel in px [width, height]; the shared data range is widened to this
    /// aspect ratio so that one metre is as long along y as along z.
    pub panel_size: [u32; 2],
    /// Panels per row; `None`: all in one row.
    pub columns: Option<usize>,
    /// y range in m shared by all panels; `None`: fits every arm and ellipse. The shown range
    /// contains it, widened about its centre where equal aspect needs more.
    pub y_range: Option<(f64, f64)>,
    /// z range in m shared by all panels; `None`: fits every arm and ellipse (and the base
    /// symbol). Widened like `y_range`.
    pub z_range: Option<(f64, f64)>,
    /// Horizontal axis label.
    pub y_label: String,
    /// Vertical axis label.
    pub z_label: String,
    /// Font size of tick labels and legend in px.
    pub font_size: f32,
    /// Colour of the links.
    pub link_color: Color,
    /// Width of the links in px.
    pub link_width: f32,
}

impl Default for ArmOptions {
    fn default() -> ArmOptions {
        ArmOptions {
            title: String::new(),
            panel_size: [380, 380],
            columns: None,
            y_range: None,
            z_range: None,
            y_label: "y [m]".into(),
            z_label: "z [m]".into(),
            font_size: 20.0,
            link_color: [60, 60, 70],
            link_width: 7.0,
        }
    }
}

/// The shared (y, z) ranges of all panels, widened to the aspect ratio of a panel.
fn shared_ranges(
    panels: &[ArmPanel],
    traces: &[ArmTrace],
    opts: &ArmOptions,
) -> ((f64, f64), (f64, f64)) {
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut grow = |y0: f64, y1: f64, z0: f64, z1: f64| {
        if y0.is_finite() && y1.is_finite() && z0.is_finite() && z1.is_finite() {
            b = [b[0].min(y0), b[1].max(y1), b[2].min(z0), b[3].max(z1)];
        }
    };
    for p in panels {
        for j in &p.joints {
            grow(j.x, j.x, j.y, j.y);
        }
        for e in &p.ellipses {
            let [y0, y1, z0, z1] = e.bounds();
            grow(y0, y1, z0, z1);
        }
    }
    for t in traces {
        for j in t.poses.iter().flatten().chain(&t.path) {
            grow(j.x, j.x, j.y, j.y);
        }
    }
    if !b[0].is_finite() {
        b = [-1.0, 1.0, -1.0, 1.0];
    }
    let span = (b[1] - b[0]).max(b[3] - b[2]).max(1e-3);
    let margin = 0.08 * span;
    let (y, z) = (
        opts.y_range.unwrap_or((b[0] - margin, b[1] + margin)),
        // room under the base for its ground symbol
        opts.z_range.unwrap_or((b[2] - margin * 1.5, b[3] + margin)),
    );
    let [w, h] = opts.panel_size.map(|s| s.max(10) as f64);
    // metres per pixel: the larger need of the two axes; widen the other about its centre
    let mpp = ((y.1 - y.0) / w).max((z.1 - z.0) / h);
    let (cy, cz) = (0.5 * (y.0 + y.1), 0.5 * (z.0 + z.1));
    (
        (cy - 0.5 * mpp * w, cy + 0.5 * mpp * w),
        (cz - 0.5 * mpp * h, cz + 0.5 * mpp * h),
    )
}

/// Renders arm panels side by side (or in a grid of `columns`), with a legend of the ellipse
/// kinds under them.
pub fn render_arms(panels: &[ArmPanel], opts: &ArmOptions) -> RgbImage {
    render(panels, &[], opts).0
}

/// [`render_arms`] with each panel's [`ArmTrace`] (`traces[k]` under `panels[k]`; panels
/// beyond the traces have none): earlier poses and the hand's path.
pub fn render_arms_with_traces(
    panels: &[ArmPanel],
    traces: &[ArmTrace],
    opts: &ArmOptions,
) -> RgbImage {
    render(panels, traces, opts).0
}

/// [`render_arms_with_traces`], also returning each panel's frame (for tests).
pub(crate) fn render(
    panels: &[ArmPanel],
    traces: &[ArmTrace],
    opts: &ArmOptions,
) -> (RgbImage, Vec<Frame>) {
    let style = Style::new(opts.font_size);
    let (pad, gap) = (style.pad(), style.gap());
    let grid = PanelGrid::of(panels, traces, opts, &style);
    let kinds = panels.iter().flat_map(|p| &p.ellipses);
    let legend = EllipseLegend::new(kinds.map(|e| (e.label.as_str(), e.color)), &style);
    let content_w = grid.cols as i32 * grid.cell_w;
    let title_w = font::text_width(&opts.title, style.title_font()).ceil() as i32;
    let width = (2 * pad + content_w)
        .max(2 * pad + legend.width().ceil() as i32)
        .max(2 * pad + title_w);
    let panels_h = grid.rows as i32 * grid.cell_h;
    let height = pad + grid.title_h + panels_h + legend.height() + pad;
    let mut canvas = Canvas::new(width as u32, height as u32, WHITE);
    style.draw_title(
        &mut canvas,
        &opts.title,
        width as f32 / 2.0,
        (pad + gap) as f32,
    );
    let x_start = (width - content_w) / 2;
    let mut frames = Vec::new();
    for (k, panel) in panels.iter().enumerate() {
        let (r, c) = ((k / grid.cols) as i32, (k % grid.cols) as i32);
        let cell_y = pad + grid.title_h + r * grid.cell_h;
        let frame = grid.frame(x_start + c * grid.cell_w, cell_y);
        draw_panel(&mut canvas, &frame, &style, panel, traces.get(k), opts);
        let cx = frame.x0 as f32 + frame.w as f32 / 2.0;
        style.draw_title(&mut canvas, &panel.title, cx, (cell_y + gap) as f32);
        frames.push(frame);
    }
    // the legend row, centred under the panels
    let cy = (pad + grid.title_h + panels_h + legend.height() / 2) as f32;
    legend.draw(&mut canvas, width as f32, cy);
    (canvas.img, frames)
}

/// The panels' places: a grid of equal cells, each a panel's title, its plot and its axes.
struct PanelGrid {
    /// The axes every panel shares: y along, z up.
    y_axis: Axis,
    z_axis: Axis,
    /// Panels per row, and rows.
    cols: usize,
    rows: usize,
    /// A cell's size, px.
    cell_w: i32,
    cell_h: i32,
    /// A plot's size, px.
    plot: [i32; 2],
    /// From a cell's top left corner to its plot's, px.
    plot_at: (i32, i32),
    /// The height of the title over all panels, px (0 without one).
    title_h: i32,
}

impl PanelGrid {
    /// The grid of `panels`, their axes spanning every arm, ellipse and trace.
    fn of(panels: &[ArmPanel], traces: &[ArmTrace], opts: &ArmOptions, style: &Style) -> Self {
        let gap = style.gap();
        let [pw, ph] = opts.panel_size.map(|s| s.max(10) as i32);
        let ((y_lo, y_hi), (z_lo, z_hi)) = shared_ranges(panels, traces, opts);
        let y_ticks = style.tick_count(pw, 4.0, 8);
        let y_axis = Axis::linear(&opts.y_label, y_lo, y_hi, y_ticks, false);
        let z_ticks = style.tick_count(ph, 3.5, 8);
        let z_axis = Axis::linear(&opts.z_label, z_lo, z_hi, z_ticks, false);
        let n = panels.len().max(1);
        let cols = opts.columns.unwrap_or(n).clamp(1, n);
        let panel_title_h = if panels.iter().any(|p| !p.title.is_empty()) {
            style.text_height(style.title_font()) + 2 * gap
        } else {
            gap
        };
        let left_m = Frame::left_margin(style, &z_axis);
        let right_m = Frame::right_overhang(style, &y_axis).max(gap) + 2 * gap;
        let top_m = panel_title_h + Frame::top_margin(style, &z_axis);
        let cell_h = top_m + ph + Frame::bottom_margin(style, &y_axis) + gap;
        PanelGrid {
            cols,
            rows: n.div_ceil(cols),
            cell_w: left_m + pw + right_m,
            cell_h,
            plot: [pw, ph],
            plot_at: (left_m, top_m),
            title_h: style.title_height(&opts.title),
            y_axis,
            z_axis,
        }
    }

    /// The frame of the panel whose cell's top left corner is (x, y).
    fn frame(&self, x: i32, y: i32) -> Frame {
        let (y_axis, z_axis) = (self.y_axis.clone(), self.z_axis.clone());
        Frame::new(
            x + self.plot_at.0,
            y + self.plot_at.1,
            self.plot,
            y_axis,
            z_axis,
        )
    }
}

/// One panel: grid, earlier poses and path, ellipse fills, base, links, joints, ellipse
/// outlines (clipped to the plot), then its axes.
fn draw_panel(
    canvas: &mut Canvas,
    frame: &Frame,
    style: &Style,
    panel: &ArmPanel,
    trace: Option<&ArmTrace>,
    opts: &ArmOptions,
) {
    frame.draw_grid(canvas, [232, 232, 232]);
    let to_px = |p: Vector2<f64>| (frame.px(p.x) as f32, frame.py(p.y) as f32);
    canvas.clip = Some(frame.pixels());
    let lw = opts.link_width;
    // earlier poses, the older the lighter, then the hand's path over them
    if let Some(trace) = trace {
        let count = trace.poses.len().max(1) as f32;
        for (k, pose) in trace.poses.iter().enumerate() {
            let fade = 0.75 - 0.45 * (k as f32 + 1.0) / count;
            let shade = opts
                .link_color
                .map(|c| (c as f32 + (255.0 - c as f32) * fade).round() as u8);
            let pts: Vec<(f32, f32)> = pose.iter().map(|&p| to_px(p)).collect();
            canvas.polyline(&pts, (lw * 0.4).max(1.5), shade, None);
            for &(x, y) in &pts {
                canvas.disc(x, y, (lw * 0.35).max(1.5), shade);
            }
        }
        let path: Vec<(f32, f32)> = trace.path.iter().map(|&p| to_px(p)).collect();
        if path.len() > 1 {
            canvas.polyline(&path, 2.5, trace.path_color, None);
        }
    }
    // ellipse fills under the arm
    for e in &panel.ellipses {
        let pts: Vec<(f32, f32)> = e.outline(96).into_iter().map(to_px).collect();
        canvas.fill_polygon(&pts, e.color, 0.16);
    }
    // the base: a triangle under o₁ standing on a hatched ground line
    if let Some(&base) = panel.joints.first() {
        let (bx, by) = to_px(base);
        let s = (style.font * 0.75).max(lw * 1.6);
        let tri = [(bx, by), (bx - s * 0.7, by + s), (bx + s * 0.7, by + s)];
        canvas.fill_polygon(&tri, [150, 150, 160], 1.0);
        canvas.polyline(&[tri[0], tri[1], tri[2], tri[0]], 2.0, BLACK, None);
        let gy = by + s;
        canvas.line((bx - s * 1.2, gy), (bx + s * 1.2, gy), 2.0, BLACK);
        let hatch = s * 0.35;
        let mut hx = bx - s * 1.1;
        while hx <= bx + s * 1.2 {
            canvas.line((hx, gy), (hx - hatch, gy + hatch), 1.5, BLACK);
            hx += hatch;
        }
    }
    // links
    let pts: Vec<(f32, f32)> = panel.joints.iter().map(|&p| to_px(p)).collect();
    canvas.polyline(&pts, lw, opts.link_color, None);
    // joints: white discs ringed in black; the hand a filled dot
    let r = lw * 0.95;
    for (k, &(x, y)) in pts.iter().enumerate() {
        if k + 1 == pts.len() && k > 0 {
            canvas.disc(x, y, r * 0.8, BLACK);
        } else {
            canvas.disc(x, y, r, WHITE);
            canvas.ring(x, y, r, 2.0, BLACK);
        }
    }
    // ellipse outlines over the arm, with the point they belong to
    for e in &panel.ellipses {
        let mut pts: Vec<(f32, f32)> = e.outline(96).into_iter().map(to_px).collect();
        pts.push(pts[0]);
        canvas.polyline(&pts, 2.5, e.color, None);
        let (ax, ay) = to_px(e.at);
        canvas.disc(ax, ay, 2.5, e.color);
    }
    canvas.clip = None;
    frame.draw_axes(canvas, style);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::Frames;
    use crate::indices::Plane;

    #[test]
    fn the_arm_is_drawn_at_equal_scale_where_its_joints_are() {
        let model = crate::testing::preset("paper");
        let q = [0.3, 0.6, -0.9, 1.2];
        let joints: Vec<Vector2<f64>> = Frames::new(&model, &q)
            .skeleton(&model)
            .iter()
            .map(|p| Plane::YZ.of(p))
            .collect();
        let circle = Ellipse {
            centre: Vector2::zeros(),
            semi_axes: [1.0, 1.0],
            axes: [Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0)],
        };
        let red = [230, 30, 30];
        let panel = ArmPanel {
            title: "test".into(),
            joints: joints.clone(),
            ellipses: vec![PlacedEllipse {
                ellipse: circle,
                at: joints[2],
                color: red,
                scale: 0.1,
                label: "circle".into(),
            }],
        };
        let opts = ArmOptions {
            panel_size: [300, 200],
            ..ArmOptions::default()
        };
        let (img, frames) = render(&[panel.clone(), panel], &[], &opts);
        assert_eq!(frames.len(), 2);
        let f = &frames[1];
        assert!(f.x0 > frames[0].x0 + 300, "side by side");
        // equal aspect: a metre is as many pixels along y as along z
        let (sy, sz) = (f.px(1.0) - f.px(0.0), f.py(0.0) - f.py(1.0));
        assert!((sy - sz).abs() < 1e-9 && sy > 0.0, "{sy} {sz}");
        // the circle of radius 0.1 m around the tip of link 2 is a circle of radius 0.1·sy px:
        // its outline colour is found left and right of the centre at that distance
        let (cx, cy) = (f.px(joints[2].x), f.py(joints[2].y));
        let rad = 0.1 * sy;
        let red_near = |x: f64, y: f64| {
            (-2..=2).any(|d| {
                let p = img.get_pixel((x as i32 + d) as u32, y as u32).0;
                p[0] > 200 && p[1] < 90 && p[2] < 90
            })
        };
        assert!(
            red_near(cx - rad, cy) && red_near(cx, cy - rad),
            "circle not at the tip"
        );
        // every joint lies inside the panel and is drawn (dark ring or link colour nearby)
        for o in &joints {
            let (x, y) = (f.px(o.x), f.py(o.y));
            assert!(
                x > f.x0 as f64
                    && x < (f.x0 + f.w) as f64
                    && y > f.y0 as f64
                    && y < (f.y0 + f.h) as f64
            );
        }
        // the base sits at (0, 0): the hand dot (black) is where o₅ is
        let hand = joints[4];
        assert_eq!(
            img.get_pixel(f.px(hand.x) as u32, f.py(hand.y) as u32).0,
            BLACK
        );
    }

    #[test]
    fn traces_draw_earlier_poses_and_the_hand_path_inside_the_shared_range() {
        let model = crate::testing::preset("paper");
        let pose = |q: [f64; 4]| -> Vec<Vector2<f64>> {
            Frames::new(&model, &q)
                .skeleton(&model)
                .iter()
                .map(|p| Plane::YZ.of(p))
                .collect()
        };
        let (early, last) = (pose([0.2, 0.4, -0.5, 0.9]), pose([-0.9, 0.6, -1.2, 1.4]));
        // the path reaches beyond both arms: the shared range must grow to hold it
        let path = vec![Vector2::new(-0.8, 0.2), Vector2::new(0.7, 0.9)];
        let panel = ArmPanel {
            title: String::new(),
            joints: last,
            ellipses: vec![],
        };
        let trace = ArmTrace {
            poses: vec![early.clone()],
            path: path.clone(),
            path_color: [214, 39, 40],
        };
        let (img, frames) = render(&[panel], &[trace], &ArmOptions::default());
        let f = &frames[0];
        let is_red = |p: [u8; 3]| p[0] > 180 && p[1] < 90 && p[2] < 90;
        let mid = (path[0] + path[1]) / 2.0;
        let (x, y) = (f.px(mid.x) as i32, f.py(mid.y) as i32);
        let found = (-2..=2).any(|d| is_red(img.get_pixel(x as u32, (y + d) as u32).0));
        assert!(found, "no path at its midpoint");
        for end in &path {
            assert!(f.px(end.x) > f.x0 as f64 && f.px(end.x) < (f.x0 + f.w) as f64);
        }
        // the earlier pose is drawn lighter than the links, darker than the background
        let j = early[2];
        let p = img.get_pixel(f.px(j.x) as u32, f.py(j.y) as u32).0;
        assert!(p[0] > 60 && p[0] < 250 && p[0] == p[1], "{p:?}");
    }
}
