//! The branch-and-bound over boxes of (t, layout numbers) behind [`super::certify`].

use super::{CertifyOptions, Failure, FailureKind, Witness};
use crate::error::Result;
use crate::feasibility::{Constraint, PointValues};
use crate::interval::{Gradient, Interval};
use crate::linalg::det_adjugate4;
use crate::model::Model;
use crate::robot::Geometry;
use crate::scalar::Scalar;
use crate::statics::forces_with_adjugate;
use crate::trajectory::Trajectory;
use crate::wrench::{force_sensitivities, worst_case_forces, WrenchFrame};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// Pieces of the exercise are cut to at most this long (s) before the search, so that the
/// two cores share the work and no box spans a whole exercise.
const MAX_PIECE_S: f64 = 0.5;

/// One proof obligation: a constraint of the limits, or one limb pair of the OTS floor.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Item {
    Whole(Constraint),
    OtsPair(usize, usize),
}

impl Item {
    fn constraint(&self) -> Constraint {
        match self {
            Item::Whole(c) => *c,
            Item::OtsPair(..) => Constraint::Ots,
        }
    }
}

/// What the search needs at every box.
struct Context<'a> {
    model: &'a Model,
    traj: &'a Trajectory,
    opts: &'a CertifyOptions,
    items: Vec<Item>,
    det_ref: f64,
    nominal: [f64; 11],
    /// Half-widths of the tolerance box (zeros without one).
    half: [f64; 11],
    /// Whether the layout numbers are variables (a tolerance).
    builds: bool,
    budget: AtomicUsize,
    /// Boxes one piece may use.
    share: usize,
}

/// The values of every item at (t, geometry) over a number type; `None` where an item has no
/// enclosure (forces where det Φx may vanish).
fn item_values<T: Scalar>(ctx: &Context, t: T, geometry: [T; 11]) -> Result<Vec<Option<T>>> {
    let limits = &ctx.opts.check.limits;
    let model = Model::derived(
        Arc::clone(ctx.model.shared_robot()),
        Geometry::from_array(geometry),
    );
    let state = ctx.traj.state_at(t)?;
    let kin = model.kinematics(&state.pose);
    let (det, adj) = det_adjugate4(&kin.jacobian);
    let forces = if limits.needs_forces() {
        forces_with_adjugate(
            model.robot(),
            &kin,
            det,
            &adj,
            &crate::statics::PoseMotion {
                rate: state.velocity,
                acceleration: state.acceleration,
            },
            &ctx.opts.check.load,
            state.wrench.as_ref(),
            &ctx.opts.check.statics,
        )
        .filter(|f| f.iter().all(|v| v.is_finite()))
    } else {
        None
    };
    // Over a wrench box the force limits read the worst case, enclosed like the nominal forces.
    let worst_forces = match (&limits.wrench_box, forces) {
        (Some(b), Some(f0)) => {
            let point = match b.frame {
                WrenchFrame::Platform if state.wrench.is_none() => ctx.opts.check.load.point_m,
                _ => [0.0; 3],
            };
            let s = force_sensitivities(&kin, det, &adj, b.frame, point);
            Some(worst_case_forces(&f0, &s, b))
        }
        _ => None,
    };
    let p = PointValues {
        det,
        lengths: kin.lengths,
        cos_joint_angles: kin.cos_joint_angles(),
        ots_angle: None,
        forces: Some(forces),
        worst_forces,
    };
    let det_ref = T::from_f64(ctx.det_ref);
    let floor = limits.ots_floor_deg().to_radians();
    let (sf, cf) = floor.sin_cos();
    Ok(ctx
        .items
        .iter()
        .map(|item| match *item {
            Item::Whole(c @ Constraint::Force(_)) => forces.map(|_| c.value(limits, &p, det_ref)),
            Item::Whole(c) => Some(c.value(limits, &p, det_ref)),
            Item::OtsPair(i, j) => {
                let (a, b) = ((adj[(2, i)], adj[(3, i)]), (adj[(2, j)], adj[(3, j)]));
                let cross = (a.0 * b.1 - a.1 * b.0).abs();
                let dot = (a.0 * b.0 + a.1 * b.1).abs();
                Some(cross * cf - dot * sf)
            }
        })
        .collect())
}

/// A box: a time interval and the layout numbers' ranges, with the items still open on it.
struct Cell {
    t: Interval,
    g: [Interval; 11],
    items: Vec<u16>,
}

/// What one box says of one item.
struct Enclosure {
    /// Enclosure of the value over the box.
    over: Option<Interval>,
    /// Enclosure at the box's centre.
    at_centre: Option<Interval>,
    /// |∂g/∂v|·width for each of the box's variables (t first).
    smear: [f64; 12],
    /// Midpoints of the derivative enclosures (t first): the direction of steepest descent
    /// to first order, where a violating point is looked for.
    slope: [f64; 12],
}

/// Enclosures of every item over the box: mean-value form in the `N` variables (t alone, or t
/// and the 11 layout numbers), natural enclosure in the others, intersected.
fn enclose<const N: usize>(ctx: &Context, cell: &Cell) -> Result<Vec<Enclosure>> {
    let mut x = [Interval::point(0.0); N];
    x[0] = cell.t;
    if N == 12 {
        x[1..].copy_from_slice(&cell.g);
    }
    let c: [f64; N] = std::array::from_fn(|i| x[i].mid());
    let centre_g: [Interval; 11] = if N == 12 {
        std::array::from_fn(|i| Interval::point(c[i + 1]))
    } else {
        cell.g
    };
    let at_c = item_values::<Interval>(ctx, Interval::point(c[0]), centre_g)?;
    let tv = Gradient::<N>::variable(cell.t, 0);
    let gv: [Gradient<N>; 11] = std::array::from_fn(|i| {
        if N == 12 {
            Gradient::variable(cell.g[i], i + 1)
        } else {
            Gradient::constant(cell.g[i])
        }
    });
    let over = item_values::<Gradient<N>>(ctx, tv, gv)?;
    Ok(over
        .into_iter()
        .zip(at_c)
        .map(|(o, a)| {
            let mut smear = [0.0; 12];
            let mut slope = [0.0; 12];
            let over = match (&o, a) {
                (Some(g), Some(a)) => {
                    for i in 0..N {
                        let s = g.partials[i].mag() * x[i].width();
                        smear[i] = if s.is_nan() { f64::INFINITY } else { s };
                        slope[i] = g.partials[i].mid();
                    }
                    Some(g.mean_value(a, &x, &c))
                }
                (Some(g), None) => Some(g.value),
                _ => None,
            };
            Enclosure {
                over: over.filter(|e| !e.lo().is_nan() && !e.hi().is_nan()),
                at_centre: a,
                smear,
                slope,
            }
        })
        .collect())
}

/// The enclosures of a box: with a tolerance, the cheap form (mean value in t only) first and
/// the full one only when some item is left open by it.
fn enclosures(ctx: &Context, cell: &Cell) -> Result<Vec<Enclosure>> {
    let cheap = enclose::<1>(ctx, cell)?;
    if !ctx.builds {
        return Ok(cheap);
    }
    let open = cell.items.iter().any(|&i| {
        cheap[i as usize]
            .over
            .is_none_or(|o| o.lo() < 0.0 && o.hi() >= 0.0)
    });
    if !open {
        return Ok(cheap);
    }
    let full = enclose::<12>(ctx, cell)?;
    Ok(cheap
        .into_iter()
        .zip(full)
        .map(|(a, b)| Enclosure {
            over: match (a.over, b.over) {
                (Some(x), Some(y)) => Some(x.intersect(&y)),
                (x, y) => x.or(y),
            },
            ..b
        })
        .collect())
}

/// Look for a point of the box where `item` is provably violated: the corner the first-order
/// slopes point down to (t and, with a tolerance, the layout numbers).
fn corner_witness(ctx: &Context, cell: &Cell, item: u16, e: &Enclosure) -> Result<Option<Witness>> {
    let pick = |x: Interval, slope: f64| if slope > 0.0 { x.lo() } else { x.hi() };
    let g: [f64; 11] = std::array::from_fn(|i| {
        if ctx.builds {
            pick(cell.g[i], e.slope[i + 1])
        } else {
            cell.g[i].mid()
        }
    });
    // In time the descent corner, and (with a tolerance) the centre: near a tangency in time
    // the slope says little.
    let times = [
        Some(pick(cell.t, e.slope[0])),
        ctx.builds.then(|| cell.t.mid()),
    ];
    for t in times.into_iter().flatten() {
        let v = item_values::<Interval>(ctx, Interval::point(t), g.map(Interval::point))?;
        if let Some(v) = v[item as usize].filter(|v| v.hi() < 0.0) {
            return Ok(Some(Witness {
                t,
                deviation: std::array::from_fn(|i| {
                    if ctx.builds {
                        g[i] - ctx.nominal[i]
                    } else {
                        0.0
                    }
                }),
                value_at_most: v.hi(),
            }));
        }
    }
    Ok(None)
}

/// An item not proven on a box at the resolution (or when the budget ran out).
struct Leaf {
    item: u16,
    t: [f64; 2],
    witness: Option<Witness>,
}

struct Piece {
    leaves: Vec<Leaf>,
    boxes: usize,
    exhausted: bool,
}

fn centre_witness(ctx: &Context, cell: &Cell, value: f64) -> Witness {
    Witness {
        t: cell.t.mid(),
        deviation: std::array::from_fn(|i| {
            if ctx.builds {
                cell.g[i].mid() - ctx.nominal[i]
            } else {
                0.0
            }
        }),
        value_at_most: value,
    }
}

fn leaf(cell: &Cell, item: u16, witness: Option<Witness>) -> Leaf {
    Leaf {
        item,
        t: [cell.t.lo(), cell.t.hi()],
        witness,
    }
}

fn run_piece(ctx: &Context, t: Interval) -> Result<Piece> {
    let opts = ctx.opts;
    let g0: [Interval; 11] = std::array::from_fn(|i| {
        Interval::new(ctx.nominal[i] - ctx.half[i], ctx.nominal[i] + ctx.half[i])
    });
    let g_res: [f64; 11] = std::array::from_fn(|i| 2.0 * ctx.half[i] / opts.build_resolution);
    let mut stack = vec![Cell {
        t,
        g: g0,
        items: (0..ctx.items.len() as u16).collect(),
    }];
    let mut piece = Piece {
        leaves: Vec::new(),
        boxes: 0,
        exhausted: false,
    };
    while let Some(cell) = stack.pop() {
        crate::interrupt::check()?;
        // Each piece has its share of the budget, so that a hard piece cannot leave the others
        // undecided; the total stays within the budget.
        if piece.boxes >= ctx.share || ctx.budget.fetch_add(1, Ordering::Relaxed) >= opts.max_boxes
        {
            piece.exhausted = true;
            piece
                .leaves
                .extend(cell.items.iter().map(|&item| leaf(&cell, item, None)));
            continue;
        }
        piece.boxes += 1;
        let enc = enclosures(ctx, &cell)?;
        let t_leaf = cell.t.width() <= opts.time_resolution_s;
        let g_leaf = !ctx.builds || (0..11).all(|i| cell.g[i].width() <= g_res[i]);
        // Items still open: those to bisect along the variable of largest smear, and those with
        // a violating point already found, bisected in time only to delimit the failure.
        let mut open = Vec::new();
        let mut witnessed = Vec::new();
        let mut smear = [0.0f64; 12];
        for &item in &cell.items {
            let e = &enc[item as usize];
            match e.over {
                Some(o) if o.lo() >= 0.0 => continue,
                Some(o) if o.hi() < 0.0 => {
                    let w = centre_witness(ctx, &cell, o.hi());
                    piece.leaves.push(leaf(&cell, item, Some(w)));
                    continue;
                }
                _ => {}
            }
            let mut w = e
                .at_centre
                .filter(|a| a.hi() < 0.0)
                .map(|a| centre_witness(ctx, &cell, a.hi()));
            if w.is_none() && e.over.is_some() {
                w = corner_witness(ctx, &cell, item, e)?;
            }
            let w_leaf = w.is_some() && cell.t.width() <= opts.failure_resolution_s;
            if w_leaf || (t_leaf && (g_leaf || w.is_some())) {
                piece.leaves.push(leaf(&cell, item, w));
                continue;
            }
            if w.is_some() {
                witnessed.push(item);
            } else {
                for (s, v) in smear.iter_mut().zip(e.smear) {
                    *s += v;
                }
                open.push(item);
            }
        }
        if !witnessed.is_empty() {
            let (l, r) = cell.t.bisect();
            stack.push(Cell {
                t: r,
                g: cell.g,
                items: witnessed.clone(),
            });
            stack.push(Cell {
                t: l,
                g: cell.g,
                items: witnessed,
            });
        }
        if open.is_empty() {
            continue;
        }
        // Bisect the variable of largest smear among those still wider than their resolution.
        let mut best = (f64::NEG_INFINITY, 0usize);
        for (k, s) in smear.iter().enumerate() {
            let splittable = if k == 0 {
                !t_leaf
            } else {
                ctx.builds && cell.g[k - 1].width() > g_res[k - 1]
            };
            if splittable && *s > best.0 {
                best = (*s, k);
            }
        }
        let (a, b) = if best.1 == 0 {
            let (l, r) = cell.t.bisect();
            ((l, cell.g), (r, cell.g))
        } else {
            let k = best.1 - 1;
            let (l, r) = cell.g[k].bisect();
            let (mut gl, mut gr) = (cell.g, cell.g);
            gl[k] = l;
            gr[k] = r;
            ((cell.t, gl), (cell.t, gr))
        };
        stack.push(Cell {
            t: b.0,
            g: b.1,
            items: open.clone(),
        });
        stack.push(Cell {
            t: a.0,
            g: a.1,
            items: open,
        });
    }
    Ok(piece)
}

/// How far a proof has got: the exercise is proven piece by piece (at most half a second of
/// it each, cut at its breakpoints), each piece with its share of the box budget.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Pieces proven (or given up at their budget).
    pub pieces_done: usize,
    /// Pieces in all.
    pub pieces: usize,
    /// Boxes spent so far.
    pub boxes: usize,
    /// The box budget.
    pub budget: usize,
}

/// The search's outcome.
pub(super) struct Outcome {
    pub failures: Vec<Failure>,
    pub boxes: usize,
    pub budget_exhausted: bool,
}

/// Cut the exercise at its breakpoints (and into pieces of at most [`MAX_PIECE_S`]), search
/// every piece, merge the leaves per constraint into time intervals.
pub(super) fn run(
    model: &Model,
    traj: &Trajectory,
    opts: &CertifyOptions,
    det_ref: f64,
    on_progress: &(dyn Fn(Progress) + Sync),
) -> Result<Outcome> {
    let limits = &opts.check.limits;
    let mut items = Vec::new();
    for c in limits.constraints() {
        if c == Constraint::Ots {
            for i in 0..4 {
                for j in i + 1..4 {
                    items.push(Item::OtsPair(i, j));
                }
            }
        } else {
            items.push(Item::Whole(c));
        }
    }
    let half = opts.tolerance.map_or([0.0; 11], |t| t.half_widths());
    let mut ctx = Context {
        model,
        traj,
        opts,
        items,
        det_ref,
        nominal: model.geometry().to_array(),
        half,
        builds: half.iter().any(|h| *h > 0.0),
        budget: AtomicUsize::new(0),
        share: opts.max_boxes,
    };
    let mut pieces = Vec::new();
    for w in traj.breakpoints().windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let n = ((b - a) / MAX_PIECE_S).ceil().max(1.0) as usize;
        for k in 0..n {
            let lo = if k == 0 {
                a
            } else {
                a + (b - a) * k as f64 / n as f64
            };
            let hi = if k + 1 == n {
                b
            } else {
                a + (b - a) * (k + 1) as f64 / n as f64
            };
            pieces.push(Interval::new(lo, hi));
        }
    }
    ctx.share = (opts.max_boxes / pieces.len().max(1)).max(1);
    let done = AtomicUsize::new(0);
    let results: Vec<Piece> = pieces
        .par_iter()
        .map(|t| {
            let p = run_piece(&ctx, *t)?;
            on_progress(Progress {
                pieces_done: done.fetch_add(1, Ordering::Relaxed) + 1,
                pieces: pieces.len(),
                boxes: ctx.budget.load(Ordering::Relaxed).min(opts.max_boxes),
                budget: opts.max_boxes,
            });
            Ok(p)
        })
        .collect::<Result<_>>()?;
    let boxes = results.iter().map(|p| p.boxes).sum();
    let budget_exhausted = results.iter().any(|p| p.exhausted);
    let mut leaves: Vec<Leaf> = results.into_iter().flat_map(|p| p.leaves).collect();
    Ok(Outcome {
        failures: merge(&ctx.items, &mut leaves),
        boxes,
        budget_exhausted,
    })
}

/// Merge leaves per constraint into maximal time intervals (touching ones join); an interval
/// with a witness is a genuine violation, one without is undecided.
fn merge(items: &[Item], leaves: &mut [Leaf]) -> Vec<Failure> {
    leaves.sort_by(|a, b| a.t[0].total_cmp(&b.t[0]));
    let mut out: Vec<Failure> = Vec::new();
    let mut constraints: Vec<Constraint> = Vec::new();
    for l in leaves.iter() {
        let c = items[l.item as usize].constraint();
        if !constraints.contains(&c) {
            constraints.push(c);
        }
    }
    for c in constraints {
        let mut current: Option<Failure> = None;
        for l in leaves
            .iter()
            .filter(|l| items[l.item as usize].constraint() == c)
        {
            match &mut current {
                Some(f) if l.t[0] <= f.t[1] => {
                    f.t[1] = f.t[1].max(l.t[1]);
                    if f.witness.is_none() {
                        f.witness = l.witness.clone();
                    }
                }
                _ => {
                    if let Some(f) = current.take() {
                        out.push(f);
                    }
                    current = Some(Failure {
                        t: l.t,
                        kind: FailureKind::Undecided,
                        limb: c.limb(),
                        constraint: c,
                        witness: l.witness.clone(),
                    });
                }
            }
        }
        out.extend(current);
    }
    for f in &mut out {
        if f.witness.is_some() {
            f.kind = FailureKind::of(&f.constraint);
        }
    }
    out.sort_by(|a, b| a.t[0].total_cmp(&b.t[0]));
    out
}
