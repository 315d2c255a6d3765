//! Hairer's DOP853: the explicit Runge-Kutta method of Dormand and Prince of
//! order 8 with the embedded 5th- and 3rd-order error estimators, FSAL, and
//! the continuous extension of order 7 (three more stages, evaluated only
//! when the extension is read). The scheme of Hairer, Norsett & Wanner,
//! "Solving ODEs I", section II.10 and Hairer's `dop853.f`; the tableau as
//! scipy's `dop853_coefficients.py` spells it (the published digits, more
//! than an f64 holds).
#![allow(clippy::excessive_precision)]

use super::{
    Control, Embedded, ErrorControlled, OdeSystem, StateVector, Tolerance, Trial, TrialStep,
    Unprepared,
};

// Nodes c_i, coefficients a_ij (stage i from stage j, 1-based as Hairer's),
// the 8th-order weights b_j; a_ij not named are 0.
const C2: f64 = 0.526001519587677318785587544488e-01;
const C3: f64 = 0.789002279381515978178381316732e-01;
const C4: f64 = 0.118350341907227396726757197510;
const C5: f64 = 0.281649658092772603273242802490;
const C6: f64 = 0.333333333333333333333333333333;
const C7: f64 = 0.25;
const C8: f64 = 0.307692307692307692307692307692;
const C9: f64 = 0.651282051282051282051282051282;
const C10: f64 = 0.6;
const C11: f64 = 0.857142857142857142857142857142;
const C14: f64 = 0.1;
const C15: f64 = 0.2;
const C16: f64 = 0.777777777777777777777777777778;
const A2_1: f64 = 5.26001519587677318785587544488e-2;
const A3_1: f64 = 1.97250569845378994544595329183e-2;
const A3_2: f64 = 5.91751709536136983633785987549e-2;
const A4_1: f64 = 2.95875854768068491816892993775e-2;
const A4_3: f64 = 8.87627564304205475450678981324e-2;
const A5_1: f64 = 2.41365134159266685502369798665e-1;
const A5_3: f64 = -8.84549479328286085344864962717e-1;
const A5_4: f64 = 9.24834003261792003115737966543e-1;
const A6_1: f64 = 3.7037037037037037037037037037e-2;
const A6_4: f64 = 1.70828608729473871279604482173e-1;
const A6_5: f64 = 1.25467687566822425016691814123e-1;
const A7_1: f64 = 3.7109375e-2;
const A7_4: f64 = 1.70252211019544039314978060272e-1;
const A7_5: f64 = 6.02165389804559606850219397283e-2;
const A7_6: f64 = -1.7578125e-2;
const A8_1: f64 = 3.70920001185047927108779319836e-2;
const A8_4: f64 = 1.70383925712239993810214054705e-1;
const A8_5: f64 = 1.07262030446373284651809199168e-1;
const A8_6: f64 = -1.53194377486244017527936158236e-2;
const A8_7: f64 = 8.27378916381402288758473766002e-3;
const A9_1: f64 = 6.24110958716075717114429577812e-1;
const A9_4: f64 = -3.36089262944694129406857109825;
const A9_5: f64 = -8.68219346841726006818189891453e-1;
const A9_6: f64 = 2.75920996994467083049415600797e1;
const A9_7: f64 = 2.01540675504778934086186788979e1;
const A9_8: f64 = -4.34898841810699588477366255144e1;
const A10_1: f64 = 4.77662536438264365890433908527e-1;
const A10_4: f64 = -2.48811461997166764192642586468;
const A10_5: f64 = -5.90290826836842996371446475743e-1;
const A10_6: f64 = 2.12300514481811942347288949897e1;
const A10_7: f64 = 1.52792336328824235832596922938e1;
const A10_8: f64 = -3.32882109689848629194453265587e1;
const A10_9: f64 = -2.03312017085086261358222928593e-2;
const A11_1: f64 = -9.3714243008598732571704021658e-1;
const A11_4: f64 = 5.18637242884406370830023853209;
const A11_5: f64 = 1.09143734899672957818500254654;
const A11_6: f64 = -8.14978701074692612513997267357;
const A11_7: f64 = -1.85200656599969598641566180701e1;
const A11_8: f64 = 2.27394870993505042818970056734e1;
const A11_9: f64 = 2.49360555267965238987089396762;
const A11_10: f64 = -3.0467644718982195003823669022;
const A12_1: f64 = 2.27331014751653820792359768449;
const A12_4: f64 = -1.05344954667372501984066689879e1;
const A12_5: f64 = -2.00087205822486249909675718444;
const A12_6: f64 = -1.79589318631187989172765950534e1;
const A12_7: f64 = 2.79488845294199600508499808837e1;
const A12_8: f64 = -2.85899827713502369474065508674;
const A12_9: f64 = -8.87285693353062954433549289258;
const A12_10: f64 = 1.23605671757943030647266201528e1;
const A12_11: f64 = 6.43392746015763530355970484046e-1;
const B1: f64 = 5.42937341165687622380535766363e-2;
const B6: f64 = 4.45031289275240888144113950566;
const B7: f64 = 1.89151789931450038304281599044;
const B8: f64 = -5.8012039600105847814672114227;
const B9: f64 = 3.1116436695781989440891606237e-1;
const B10: f64 = -1.52160949662516078556178806805e-1;
const B11: f64 = 2.01365400804030348374776537501e-1;
const B12: f64 = 4.47106157277725905176885569043e-2;
const A14_1: f64 = 5.61675022830479523392909219681e-2;
const A14_7: f64 = 2.53500210216624811088794765333e-1;
const A14_8: f64 = -2.46239037470802489917441475441e-1;
const A14_9: f64 = -1.24191423263816360469010140626e-1;
const A14_10: f64 = 1.5329179827876569731206322685e-1;
const A14_11: f64 = 8.20105229563468988491666602057e-3;
const A14_12: f64 = 7.56789766054569976138603589584e-3;
const A14_13: f64 = -8.298e-3;
const A15_1: f64 = 3.18346481635021405060768473261e-2;
const A15_6: f64 = 2.83009096723667755288322961402e-2;
const A15_7: f64 = 5.35419883074385676223797384372e-2;
const A15_8: f64 = -5.49237485713909884646569340306e-2;
const A15_11: f64 = -1.08347328697249322858509316994e-4;
const A15_12: f64 = 3.82571090835658412954920192323e-4;
const A15_13: f64 = -3.40465008687404560802977114492e-4;
const A15_14: f64 = 1.41312443674632500278074618366e-1;
const A16_1: f64 = -4.28896301583791923408573538692e-1;
const A16_6: f64 = -4.69762141536116384314449447206;
const A16_7: f64 = 7.68342119606259904184240953878;
const A16_8: f64 = 4.06898981839711007970213554331;
const A16_9: f64 = 3.56727187455281109270669543021e-1;
const A16_13: f64 = -1.39902416515901462129418009734e-3;
const A16_14: f64 = 2.9475147891527723389556272149;
const A16_15: f64 = -9.15095847217987001081870187138;
// The 5th-order error estimator's weights, and the 3rd-order one's
// difference from the 8th-order weights (Hairer's bhh).
const E5_1: f64 = 0.1312004499419488073250102996e-1;
const E5_6: f64 = -0.1225156446376204440720569753e+1;
const E5_7: f64 = -0.4957589496572501915214079952;
const E5_8: f64 = 0.1664377182454986536961530415e+1;
const E5_9: f64 = -0.3503288487499736816886487290;
const E5_10: f64 = 0.3341791187130174790297318841;
const E5_11: f64 = 0.8192320648511571246570742613e-1;
const E5_12: f64 = -0.2235530786388629525884427845e-1;
const BHH1: f64 = 0.244094488188976377952755905512;
const BHH9: f64 = 0.733846688281611857341361741547;
const BHH12: f64 = 0.220588235294117647058823529412e-1;
// The continuous extension's coefficients of rows 4 to 7 (Hairer's d4j .. d7j).
const D4_1: f64 = -0.84289382761090128651353491142e+1;
const D4_6: f64 = 0.56671495351937776962531783590;
const D4_7: f64 = -0.30689499459498916912797304727e+1;
const D4_8: f64 = 0.23846676565120698287728149680e+1;
const D4_9: f64 = 0.21170345824450282767155149946e+1;
const D4_10: f64 = -0.87139158377797299206789907490;
const D4_11: f64 = 0.22404374302607882758541771650e+1;
const D4_12: f64 = 0.63157877876946881815570249290;
const D4_13: f64 = -0.88990336451333310820698117400e-1;
const D4_14: f64 = 0.18148505520854727256656404962e+2;
const D4_15: f64 = -0.91946323924783554000451984436e+1;
const D4_16: f64 = -0.44360363875948939664310572000e+1;
const D5_1: f64 = 0.10427508642579134603413151009e+2;
const D5_6: f64 = 0.24228349177525818288430175319e+3;
const D5_7: f64 = 0.16520045171727028198505394887e+3;
const D5_8: f64 = -0.37454675472269020279518312152e+3;
const D5_9: f64 = -0.22113666853125306036270938578e+2;
const D5_10: f64 = 0.77334326684722638389603898808e+1;
const D5_11: f64 = -0.30674084731089398182061213626e+2;
const D5_12: f64 = -0.93321305264302278729567221706e+1;
const D5_13: f64 = 0.15697238121770843886131091075e+2;
const D5_14: f64 = -0.31139403219565177677282850411e+2;
const D5_15: f64 = -0.93529243588444783865713862664e+1;
const D5_16: f64 = 0.35816841486394083752465898540e+2;
const D6_1: f64 = 0.19985053242002433820987653617e+2;
const D6_6: f64 = -0.38703730874935176555105901742e+3;
const D6_7: f64 = -0.18917813819516756882830838328e+3;
const D6_8: f64 = 0.52780815920542364900561016686e+3;
const D6_9: f64 = -0.11573902539959630126141871134e+2;
const D6_10: f64 = 0.68812326946963000169666922661e+1;
const D6_11: f64 = -0.10006050966910838403183860980e+1;
const D6_12: f64 = 0.77771377980534432092869265740;
const D6_13: f64 = -0.27782057523535084065932004339e+1;
const D6_14: f64 = -0.60196695231264120758267380846e+2;
const D6_15: f64 = 0.84320405506677161018159903784e+2;
const D6_16: f64 = 0.11992291136182789328035130030e+2;
const D7_1: f64 = -0.25693933462703749003312586129e+2;
const D7_6: f64 = -0.15418974869023643374053993627e+3;
const D7_7: f64 = -0.23152937917604549567536039109e+3;
const D7_8: f64 = 0.35763911791061412378285349910e+3;
const D7_9: f64 = 0.93405324183624310003907691704e+2;
const D7_10: f64 = -0.37458323136451633156875139351e+2;
const D7_11: f64 = 0.10409964950896230045147246184e+3;
const D7_12: f64 = 0.29840293426660503123344363579e+2;
const D7_13: f64 = -0.43533456590011143754432175058e+2;
const D7_14: f64 = 0.96324553959188282948394950600e+2;
const D7_15: f64 = -0.39177261675615439165231486172e+2;
const D7_16: f64 = -0.14972683625798562581422125276e+3;

/// DOP853 as an [`Embedded`] method for the step loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Dop853Method;

error_controlled!(
    /// Error-controlled DOP853 integrator: order 8, continuous extension of
    /// order 7.
    Dop853,
    Dop853Method
);

/// The weighted RMS error of DOP853's combined estimator (Hairer's
/// `dop853.f`): `|h| err5^2 / sqrt(n (err5^2 + 0.01 err3^2))` with both
/// estimates weighted by `atol + rtol max(|y0|, |y1|)`.
#[inline]
fn error_norm<S: StateVector>(tol: &Tolerance, h: f64, e5: &S, e3: &S, y0: &S, y1: &S) -> f64 {
    let (mut sum5, mut sum3) = (0.0, 0.0);
    for (i, (e5, e3)) in e5.as_slice().iter().zip(e3.as_slice()).enumerate() {
        let scale = tol.atol + tol.rtol * y0.as_slice()[i].abs().max(y1.as_slice()[i].abs());
        sum5 += (e5 / scale) * (e5 / scale);
        sum3 += (e3 / scale) * (e3 / scale);
    }
    let denominator = sum5 + 0.01 * sum3;
    if denominator > 0.0 {
        h.abs() * sum5 / (denominator * S::DIM as f64).sqrt()
    } else {
        0.0
    }
}

impl<S: StateVector> Embedded<S> for Dop853Method {
    // Hairer's DOP853 defaults: safety 0.9, the step shrinks at most 3x and
    // grows at most 6x per step, no PI stabilisation (beta = 0).
    const CONTROL: Control = Control {
        safety: 0.9,
        fac_min: 0.333,
        fac_max: 6.0,
        expo: 1.0 / 8.0,
        beta: 0.0,
        reject_max: 1.0,
    };
    const ORDER: f64 = 8.0;
    /// k1, k6 .. k13 (k2 .. k5 have no weight in the extension; k13 is the
    /// derivative at the end).
    type Stages = [S; 9];
    /// Hairer's rcont1 .. rcont8.
    type Dense = [S; 8];

    explicit_pair!(|sys, tol, (t, y, k1, h, t_new)| {
        let k1 = *k1;
        let y = *y;
        let k2 = sys.f(t + C2 * h, &(y + k1 * (A2_1 * h)));
        let k3 = sys.f(t + C3 * h, &(y + (k1 * A3_1 + k2 * A3_2) * h));
        let k4 = sys.f(t + C4 * h, &(y + (k1 * A4_1 + k3 * A4_3) * h));
        let k5 = sys.f(t + C5 * h, &(y + (k1 * A5_1 + k3 * A5_3 + k4 * A5_4) * h));
        let k6 = sys.f(t + C6 * h, &(y + (k1 * A6_1 + k4 * A6_4 + k5 * A6_5) * h));
        let k7 = sys.f(
            t + C7 * h,
            &(y + (k1 * A7_1 + k4 * A7_4 + k5 * A7_5 + k6 * A7_6) * h),
        );
        let k8 = sys.f(
            t + C8 * h,
            &(y + (k1 * A8_1 + k4 * A8_4 + k5 * A8_5 + k6 * A8_6 + k7 * A8_7) * h),
        );
        let k9 = sys.f(
            t + C9 * h,
            &(y + (k1 * A9_1 + k4 * A9_4 + k5 * A9_5 + k6 * A9_6 + k7 * A9_7 + k8 * A9_8) * h),
        );
        let k10 = sys.f(
            t + C10 * h,
            &(y + (k1 * A10_1
                + k4 * A10_4
                + k5 * A10_5
                + k6 * A10_6
                + k7 * A10_7
                + k8 * A10_8
                + k9 * A10_9)
                * h),
        );
        let k11 = sys.f(
            t + C11 * h,
            &(y + (k1 * A11_1
                + k4 * A11_4
                + k5 * A11_5
                + k6 * A11_6
                + k7 * A11_7
                + k8 * A11_8
                + k9 * A11_9
                + k10 * A11_10)
                * h),
        );
        let k12 = sys.f(
            t_new,
            &(y + (k1 * A12_1
                + k4 * A12_4
                + k5 * A12_5
                + k6 * A12_6
                + k7 * A12_7
                + k8 * A12_8
                + k9 * A12_9
                + k10 * A12_10
                + k11 * A12_11)
                * h),
        );
        let increment =
            k1 * B1 + k6 * B6 + k7 * B7 + k8 * B8 + k9 * B9 + k10 * B10 + k11 * B11 + k12 * B12;
        let y_new = y + increment * h;
        let k13 = sys.f(t_new, &y_new);
        let e5 = k1 * E5_1
            + k6 * E5_6
            + k7 * E5_7
            + k8 * E5_8
            + k9 * E5_9
            + k10 * E5_10
            + k11 * E5_11
            + k12 * E5_12;
        let e3 = increment - k1 * BHH1 - k9 * BHH9 - k12 * BHH12;
        let err = error_norm(tol, h, &e5, &e3, &y, &y_new);
        Trial {
            y: y_new,
            dy: k13,
            // A NaN anywhere makes the step a rejection.
            err: if err.is_finite() { err } else { f64::INFINITY },
            stages: [k1, k6, k7, k8, k9, k10, k11, k12, k13],
        }
    });

    /// The three more stages of the extension, then its coefficients.
    #[inline]
    fn dense<O: OdeSystem<S>>(sys: &mut O, t0: f64, k: &[S; 9], y0: &S, y1: &S, h: f64) -> [S; 8] {
        let [k1, k6, k7, k8, k9, k10, k11, k12, k13] = *k;
        let y0 = *y0;
        let k14 = sys.f(
            t0 + C14 * h,
            &(y0 + (k1 * A14_1
                + k7 * A14_7
                + k8 * A14_8
                + k9 * A14_9
                + k10 * A14_10
                + k11 * A14_11
                + k12 * A14_12
                + k13 * A14_13)
                * h),
        );
        let k15 = sys.f(
            t0 + C15 * h,
            &(y0 + (k1 * A15_1
                + k6 * A15_6
                + k7 * A15_7
                + k8 * A15_8
                + k11 * A15_11
                + k12 * A15_12
                + k13 * A15_13
                + k14 * A15_14)
                * h),
        );
        let k16 = sys.f(
            t0 + C16 * h,
            &(y0 + (k1 * A16_1
                + k6 * A16_6
                + k7 * A16_7
                + k8 * A16_8
                + k9 * A16_9
                + k13 * A16_13
                + k14 * A16_14
                + k15 * A16_15)
                * h),
        );
        let dy = *y1 - y0;
        macro_rules! row {
            ($d1:ident, $d6:ident, $d7:ident, $d8:ident, $d9:ident, $d10:ident, $d11:ident,
             $d12:ident, $d13:ident, $d14:ident, $d15:ident, $d16:ident) => {
                (k1 * $d1
                    + k6 * $d6
                    + k7 * $d7
                    + k8 * $d8
                    + k9 * $d9
                    + k10 * $d10
                    + k11 * $d11
                    + k12 * $d12
                    + k13 * $d13
                    + k14 * $d14
                    + k15 * $d15
                    + k16 * $d16)
                    * h
            };
        }
        [
            y0,
            dy,
            k1 * h - dy,
            dy * 2.0 - (k13 + k1) * h,
            row!(
                D4_1, D4_6, D4_7, D4_8, D4_9, D4_10, D4_11, D4_12, D4_13, D4_14, D4_15, D4_16
            ),
            row!(
                D5_1, D5_6, D5_7, D5_8, D5_9, D5_10, D5_11, D5_12, D5_13, D5_14, D5_15, D5_16
            ),
            row!(
                D6_1, D6_6, D6_7, D6_8, D6_9, D6_10, D6_11, D6_12, D6_13, D6_14, D6_15, D6_16
            ),
            row!(
                D7_1, D7_6, D7_7, D7_8, D7_9, D7_10, D7_11, D7_12, D7_13, D7_14, D7_15, D7_16
            ),
        ]
    }

    /// Hairer's CONTD8.
    #[inline]
    fn interpolate(r: &[S; 8], theta: f64) -> S {
        let s1 = 1.0 - theta;
        let inner = r[4] + (r[5] + (r[6] + r[7] * theta) * s1) * theta;
        r[0] + (r[1] + (r[2] + (r[3] + inner * s1) * theta) * s1) * theta
    }
}

/// One step of DOP853 of size `h` from `(t, y)`, without error control, and
/// its continuous extension at `thetas` (fractions of the step): for
/// cross-checks against other implementations of the same tableau.
pub fn step_with_extension<S: StateVector, O: OdeSystem<S>>(
    sys: &mut O,
    t: f64,
    y: &S,
    h: f64,
    thetas: &[f64],
) -> (S, Vec<S>) {
    let f0 = sys.f(t, y);
    let tol = Tolerance {
        rtol: 1.0,
        atol: 1.0,
    };
    let step = TrialStep {
        t,
        y,
        f0: &f0,
        h,
        t_new: t + h,
    };
    let trial = <Dop853Method as Embedded<S>>::trial(sys, &(), &tol, step);
    let dense = Dop853Method::dense(sys, t, &trial.stages, y, &trial.y, h);
    let at = thetas
        .iter()
        .map(|&theta| <Dop853Method as Embedded<S>>::interpolate(&dense, theta))
        .collect();
    (trial.y, at)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::test_problems::*;
    use crate::solver::{Ode, Solver};
    use nalgebra::Vector2;

    /// The 8th-order solution of fixed steps (no error control): the global
    /// error at t = 16 on the oscillator falls as h^8.
    #[test]
    fn observed_order_is_eight() {
        let error = |h: f64| {
            let mut sys = Ode(oscillator);
            let (mut t, mut y) = (0.0, oscillator_exact(0.0));
            for _ in 0..(16.0 / h).round() as usize {
                let k1 = oscillator(t, &y);
                let step = TrialStep::full(t, &y, &k1, h);
                y = Dop853Method::trial(&mut sys, &(), &ANY_TOLERANCE, step).y;
                t += h;
            }
            (y - oscillator_exact(16.0)).amax()
        };
        assert_order(error, [0.8, 0.4, 0.2], 8.0, 0.2, "observed");
    }

    /// A seventh-order interpolant: its error inside a step (of `h` from
    /// t = 0.3, against the exact solution at nine points) scales as h^8,
    /// on the oscillator and on a growing exponential.
    #[test]
    fn continuous_extension_is_of_order_seven() {
        let oscillating = |h| {
            let sys = &mut Ode(oscillator);
            extension_error::<Dop853Method>(sys, &(), oscillator_exact, 0.3, h)
        };
        let what = "interpolation error (oscillator)";
        assert_order(oscillating, [0.8, 0.4, 0.2], 8.0, 0.2, what);
        fn growing(_t: f64, y: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(y[0], 2.0 * y[1])
        }
        fn growing_exact(t: f64) -> Vector2<f64> {
            Vector2::new(t.exp(), (2.0 * t).exp())
        }
        let growth = |h| {
            let sys = &mut Ode(growing);
            extension_error::<Dop853Method>(sys, &(), growing_exact, 0.3, h)
        };
        let what = "interpolation error (exponential)";
        assert_order(growth, [0.4, 0.2, 0.1], 8.0, 0.3, what);
    }

    #[test]
    fn tolerance_is_honoured_and_steps_land_exactly() {
        let mut errors = vec![];
        for tol in [1e-4, 1e-8, 1e-12] {
            let e = oscillator_error_landing_each_second(Solver::Dop853(Dop853::new(tol, tol)));
            errors.push(e);
            assert!(e < 1e3 * tol, "tol {tol}: error {e}");
        }
        assert!(
            errors[0] > 30.0 * errors[1] && errors[1] > 30.0 * errors[2],
            "{errors:?}"
        );
    }

    /// DOP853 takes far fewer steps than Dormand-Prince 5(4) at a tight
    /// tolerance (what it is for).
    #[test]
    fn fewer_steps_than_dormand_prince_at_tight_tolerance() {
        let steps = |mut solver: Solver<Vector2<f64>>| {
            let mut n = 0;
            let mut count = Ode(|t, y: &Vector2<f64>| {
                n += 1;
                oscillator(t, y)
            });
            let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
            solver.advance(&mut count, &mut t, &mut y, 10.0).unwrap();
            n
        };
        let dop = steps(Solver::Dop853(Dop853::new(1e-12, 1e-12)));
        let dp5 = steps(Solver::DormandPrince45(
            crate::solver::DormandPrince45::new(1e-12, 1e-12),
        ));
        assert!(
            2 * dop < dp5,
            "right-hand sides: DOP853 {dop}, Dormand-Prince {dp5}"
        );
    }
}
