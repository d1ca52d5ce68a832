//! Stick-figure animation of a run as one self-contained HTML file: the
//! frames are embedded as JSON and drawn into an inline SVG by a few lines
//! of script (play/pause, time slider). No external assets.
use super::simulation::Simulation;
use super::terrain::Terrain;
use std::fmt::Write as _;

/// Appends `x` with `decimals` (<= 6) digits after the point, as
/// `{x:.decimals$}` would, but without the exact-decimal machinery of
/// `core::fmt` (an animation holds tens of thousands of numbers): the value
/// is rounded once at its scaled integer, so a tie may round the other way
/// than `core::fmt` does. Non-finite or huge values fall back to `core::fmt`.
fn fixed(out: &mut String, x: f64, decimals: usize) {
    const SCALE: [f64; 7] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6];
    let d = decimals.min(6);
    let scaled = (x * SCALE[d]).round();
    if scaled.is_nan() || scaled.abs() >= 1e15 {
        let _ = write!(out, "{x:.d$}");
        return;
    }
    let mut m = scaled.abs() as u64;
    // Digits from the last, into a buffer that holds the longest (15
    // digits, the point, a leading zero).
    let mut buf = [b'0'; 24];
    let mut i = buf.len();
    for k in 0.. {
        if k == d && d > 0 {
            i -= 1;
            buf[i] = b'.';
        }
        if k > d && m == 0 {
            break;
        }
        i -= 1;
        buf[i] = b'0' + (m % 10) as u8;
        m /= 10;
    }
    if x < 0.0 && scaled != 0.0 {
        out.push('-');
    }
    out.extend(buf[i..].iter().map(|&b| char::from(b)));
}

/// The animation page of a finished run.
pub fn animation_html(sim: &Simulation) -> String {
    let mut frames = String::from("[");
    for (k, f) in sim.frames.iter().enumerate() {
        if k > 0 {
            frames.push(',');
        }
        // hip, knees, ankles, soles, trunk direction, see-saw angles
        let l = &f.links;
        frames.push('[');
        fixed(&mut frames, f.t, 4);
        for v in [l[0].x, l[0].y, l[0].z] {
            frames.push(',');
            fixed(&mut frames, v, 4);
        }
        for i in [1usize, 2, 3, 4, 5, 6] {
            for v in [l[i].x, l[i].y] {
                frames.push(',');
                fixed(&mut frames, v, 4);
            }
        }
        for s in f.soles {
            frames.push(',');
            fixed(&mut frames, s, 4);
        }
        for i in 0..sim.seesaws().len() {
            frames.push(',');
            fixed(&mut frames, f.seesaw[i], 5);
        }
        frames.push(']');
    }
    frames.push(']');
    // Terrain polyline over the visited range.
    let (mut xmin, mut xmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for f in &sim.frames {
        xmin = xmin.min(f.links[0].x);
        xmax = xmax.max(f.links[0].x);
    }
    if !xmin.is_finite() {
        (xmin, xmax) = (0.0, 0.0);
    }
    let (x0, x1) = (xmin - 1.5, xmax + 1.5);
    let mut ground = String::from("[");
    match sim.engine().terrain() {
        Terrain::Flat { height } => {
            let _ = write!(ground, "[{x0:.3},{height:.4}],[{x1:.3},{height:.4}]");
        }
        Terrain::Profile(p) => {
            let pts: Vec<[f64; 2]> = p.points().collect();
            let _ = write!(ground, "[{x0:.3},{:.4}]", p.height(x0));
            for q in pts.iter().filter(|q| q[0] > x0 && q[0] < x1) {
                let _ = write!(ground, ",[{:.4},{:.4}]", q[0], q[1]);
            }
            let _ = write!(ground, ",[{x1:.3},{:.4}]", p.height(x1));
        }
    }
    ground.push(']');
    let mut planks = String::from("[");
    for (i, s) in sim.seesaws().iter().enumerate() {
        if i > 0 {
            planks.push(',');
        }
        let sp = s.spec();
        let _ = write!(
            planks,
            "{{\"px\":{},\"pz\":{},\"back\":{},\"front\":{},\"top\":{},\"th\":{}}}",
            sp.pivot[0], sp.pivot[1], sp.back, sp.front, sp.top, sp.thickness
        );
    }
    planks.push(']');
    let title = html_escape(&sim.scene().file);
    TEMPLATE
        .replace("__TITLE__", &title)
        .replace("__FRAMES__", &frames)
        .replace("__GROUND__", &ground)
        .replace("__PLANKS__", &planks)
        .replace("__X0__", &format!("{x0:.3}"))
        .replace("__X1__", &format!("{x1:.3}"))
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

const TEMPLATE: &str = r##"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>seawalk: __TITLE__</title>
<style>body{font-family:sans-serif;margin:1em}svg{border:1px solid #ccc;background:#fafafa}</style>
</head><body>
<h3>seawalk simulate: __TITLE__</h3>
<svg id="v" width="960" height="540"></svg><br>
<button id="play">pause</button>
<input id="slider" type="range" min="0" value="0" style="width:700px">
<span id="time"></span>
<script>
const F = __FRAMES__;
const G = __GROUND__;
const P = __PLANKS__;
const X0 = __X0__, X1 = __X1__;
const svg = document.getElementById('v');
// A long run is followed by a window of at most 5 m around the hip.
const WM = Math.min(X1 - X0, 5.0);
const W = 960, H = 540, S = Math.min(W / WM, H / 1.6);
const zb = -0.25;
const sx = x => (x - X0) * S, sz = z => H - (z - zb) * S;
const NS = 'http://www.w3.org/2000/svg';
const world = document.createElementNS(NS, 'g'); svg.appendChild(world);
function el(tag, attrs) { const e = document.createElementNS(NS, tag); for (const k in attrs) e.setAttribute(k, attrs[k]); world.appendChild(e); return e; }
el('polyline', {points: G.map(p => sx(p[0]) + ',' + sz(p[1])).join(' '), fill: 'none', stroke: '#555', 'stroke-width': 2});
const planks = P.map(() => el('polygon', {fill: '#c96', stroke: '#753'}));
const trunk = el('line', {stroke: '#222', 'stroke-width': 6});
const legs = [el('polyline', {fill: 'none', stroke: '#1565c0', 'stroke-width': 4}),
              el('polyline', {fill: 'none', stroke: '#c62828', 'stroke-width': 4})];
const hip = el('circle', {r: 5, fill: '#222'});
const slider = document.getElementById('slider');
slider.max = F.length - 1;
function rot(a, u, w) { return [u * Math.cos(a) + w * Math.sin(a), -u * Math.sin(a) + w * Math.cos(a)]; }
function draw(k) {
  const f = F[k]; if (!f) return;
  const [t, hx, hz, phi] = f;
  const cx = Math.min(Math.max(hx - 0.4 * WM, X0), X1 - WM);
  world.setAttribute('transform', 'translate(' + (-(cx - X0) * S) + ',0)');
  const top = rot(phi, 0, 0.5);
  trunk.setAttribute('x1', sx(hx)); trunk.setAttribute('y1', sz(hz));
  trunk.setAttribute('x2', sx(hx + top[0])); trunk.setAttribute('y2', sz(hz + top[1]));
  hip.setAttribute('cx', sx(hx)); hip.setAttribute('cy', sz(hz));
  for (let leg = 0; leg < 2; leg++) {
    const b = 4 + 6 * leg, s = 16 + 4 * leg;
    const pts = [[hx, hz], [f[b + 2], f[b + 3]], [f[b + 4], f[b + 5]], [f[s], f[s + 1]], [f[s + 2], f[s + 3]], [f[b + 4], f[b + 5]]];
    legs[leg].setAttribute('points', pts.map(p => sx(p[0]) + ',' + sz(p[1])).join(' '));
  }
  P.forEach((p, i) => {
    const a = f[24 + i], b = p.top - p.th;
    const c = [[-p.back, p.top], [p.front, p.top], [p.front, b], [-p.back, b]].map(q => { const r = rot(a, q[0], q[1]); return sx(p.px + r[0]) + ',' + sz(p.pz + r[1]); });
    planks[i].setAttribute('points', c.join(' '));
  });
  document.getElementById('time').textContent = 't = ' + t.toFixed(3) + ' s';
  slider.value = k;
}
let k = 0, playing = true, last = null;
const dt = F.length > 1 ? F[1][0] - F[0][0] : 0.02;
function loop(ts) {
  if (playing) { if (last === null) last = ts; const n = Math.floor((ts - last) / 1000 / dt); if (n > 0) { k = (k + n) % F.length; last += n * dt * 1000; draw(k); } }
  requestAnimationFrame(loop);
}
document.getElementById('play').onclick = e => { playing = !playing; last = null; e.target.textContent = playing ? 'pause' : 'play'; };
slider.oninput = () => { k = +slider.value; draw(k); };
draw(0); requestAnimationFrame(loop);
</script></body></html>
"##;

#[cfg(test)]
mod tests {
    use super::fixed;
    use crate::util::Rng;

    /// Same text as `core::fmt` but at exact ties of the scaled value.
    #[test]
    fn fixed_matches_core_fmt() {
        let mut rng = Rng::new(11);
        let mut differ = 0;
        for k in 0..20_000 {
            let mag = 10f64.powi(k % 9 - 4);
            let x = rng.range(-1.0, 1.0) * mag;
            for d in [3usize, 4, 5] {
                let mut s = String::new();
                fixed(&mut s, x, d);
                let want = format!("{x:.d$}");
                // "-0.0000" from core::fmt is "0.0000" here (the same number).
                if s != want && want.trim_start_matches('-') != s {
                    differ += 1;
                    let (a, b): (f64, f64) = (s.parse().unwrap(), want.parse().unwrap());
                    let ulp = 10f64.powi(-(d as i32));
                    assert!((a - b).abs() <= 1.000001 * ulp, "{x}: {s} vs {want}");
                }
            }
        }
        assert!(differ < 20, "{differ} ties");
        let mut s = String::new();
        fixed(&mut s, f64::NAN, 4);
        fixed(&mut s, -1.5, 0);
        assert_eq!(s, format!("{:.4}{:.0}", f64::NAN, -2.0));
    }
}
