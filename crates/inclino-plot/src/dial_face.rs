//! Printable dial faces (SVG) that match the servo mapping, so the printed scale and the pointer
//! agree: the face's angle for a tilt is exactly the servo angle [`DialParams::pointer_deg`]
//! commands for it (servo 0° at the left, 180° at the right, the pivot at the centre).
use inclino_core::servo_dial::DialParams;

/// Draw a dial face: `label` (e.g. "PITCH") and the scale of `params`, `diameter_mm` across.
pub fn dial_face_svg(label: &str, params: &DialParams, diameter_mm: f64) -> String {
    let r = diameter_mm / 2.0;
    let (cx, cy) = (r + 5.0, r + 5.0);
    let (w, h) = (diameter_mm + 10.0, r + 25.0);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}mm\" height=\"{h}mm\" viewBox=\"0 0 {w} {h}\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n"
    );
    // Servo angle a (0..range) → screen angle: 180° − a·180/range from the +x axis (0° at left).
    let at = |a: f64, rr: f64| {
        let th = (180.0 - a * 180.0 / params.range_deg).to_radians();
        (cx + rr * th.cos(), cy - rr * th.sin())
    };
    s += &format!("<path d=\"M {:.3} {:.3} A {r} {r} 0 0 1 {:.3} {:.3}\" fill=\"none\" stroke=\"black\" stroke-width=\"0.4\"/>\n", cx - r, cy, cx + r, cy);
    let (lo, hi) = params.tilt_range_deg();
    let mut t = (lo / 5.0).ceil() * 5.0;
    while t <= hi + 1e-9 {
        let a = params.pointer_deg(t);
        let major = (t / 10.0).round() * 10.0 == t;
        let len = if major { 0.12 * r } else { 0.06 * r };
        let (x1, y1) = at(a, r);
        let (x2, y2) = at(a, r - len);
        s += &format!("<line x1=\"{x1:.3}\" y1=\"{y1:.3}\" x2=\"{x2:.3}\" y2=\"{y2:.3}\" stroke=\"black\" stroke-width=\"{}\"/>\n", if major { 0.5 } else { 0.25 });
        if major {
            let (xt, yt) = at(a, r - 0.22 * r);
            s += &format!(
                "<text x=\"{xt:.3}\" y=\"{yt:.3}\" font-family=\"sans-serif\" font-size=\"{:.2}\" text-anchor=\"middle\" dominant-baseline=\"middle\">{}</text>\n",
                0.07 * r,
                t as i64
            );
        }
        t += 5.0;
    }
    s += &format!("<circle cx=\"{cx:.3}\" cy=\"{cy:.3}\" r=\"1.5\" fill=\"black\"/>\n");
    s += &format!(
        "<text x=\"{cx:.3}\" y=\"{:.3}\" font-family=\"sans-serif\" font-size=\"{:.2}\" text-anchor=\"middle\">{label} (°)</text>\n",
        cy + 10.0,
        0.09 * r
    );
    s += "</svg>\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_has_labelled_ticks_over_the_tilt_range() {
        let p = DialParams::default();
        let svg = dial_face_svg("PITCH", &p, 60.0);
        assert!(svg.starts_with("<svg") && svg.contains("PITCH (°)"));
        // ±60° of tilt in 5° steps: 25 ticks, 13 labelled.
        assert_eq!(svg.matches("<line").count(), 25);
        assert!(svg.contains(">-60<") && svg.contains(">0<") && svg.contains(">60<"));
    }
}
