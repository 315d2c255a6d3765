//! What an FMU state keeps of an integrator: its kind, settings and memory,
//! where it stands and the continuous extension of its last step, so that a
//! restored FMU replays bit for bit. The byte format around these numbers
//! is the FMU-state format's (`crate::snapshot`).

use super::DenseStates;
use super::driver::{Embedded, ErrorControlled, Extension, LastStep, Position};
use super::{Dop853, DormandPrince45, Rk4, Rosenbrock23, Solver, StateVector};

/// Where the numbers go.
pub(crate) trait Sink {
    fn f64(&mut self, v: f64);
    fn flag(&mut self, v: bool);
}

/// Where they come from: non-finite numbers and flags other than 0 and 1
/// are refused.
pub(crate) trait Source {
    fn f64(&mut self, what: &str) -> Result<f64, String>;
    fn flag(&mut self, what: &str) -> Result<bool, String>;
}

fn out_of_range() -> String {
    "the serialized state's solver memory is out of range".into()
}

fn write_state<S: StateVector>(out: &mut dyn Sink, y: &S) {
    y.as_slice().iter().for_each(|v| out.f64(*v));
}

fn read_state<S: StateVector>(src: &mut dyn Source, what: &str) -> Result<S, String> {
    let mut y = S::zeros();
    for v in y.as_mut_slice() {
        *v = src.f64(what)?;
    }
    Ok(y)
}

impl<S: StateVector, P: Embedded<S>> ErrorControlled<S, P> {
    /// The last step's extension must be evaluated
    /// ([`Solver::complete_extension`]); one that is not is not kept.
    fn write(&self, out: &mut dyn Sink) {
        for v in [self.tol.rtol, self.tol.atol, self.h, self.err_prev] {
            out.f64(v);
        }
        out.flag(self.rejected);
        out.flag(self.position.is_some());
        if let Some(p) = self.position {
            out.f64(p.t);
            write_state(out, &p.y);
            out.flag(p.f.is_some());
            if let Some(f) = p.f {
                write_state(out, &f);
            }
        }
        let dense = self.dense();
        out.flag(dense.is_some());
        if let Some((t0, h, d)) = dense {
            out.f64(t0);
            out.f64(h);
            let mut values = Vec::with_capacity(<P::Dense as DenseStates<S>>::LEN);
            d.to_values(&mut values);
            values.into_iter().for_each(|v| out.f64(v));
        }
    }

    fn read(src: &mut dyn Source) -> Result<Self, String> {
        let (rtol, atol) = (src.f64("rtol")?, src.f64("atol")?);
        let (h, err_prev) = (src.f64("step size")?, src.f64("error")?);
        if rtol < 0.0 || atol < 0.0 || h < 0.0 || err_prev <= 0.0 {
            return Err(out_of_range());
        }
        let mut s = Self::new(rtol, atol);
        (s.h, s.err_prev) = (h, err_prev);
        s.rejected = src.flag("rejected")?;
        if src.flag("position")? {
            let t = src.f64("integrator time")?;
            let y = read_state(src, "integrator state")?;
            let f = match src.flag("derivative")? {
                true => Some(read_state(src, "integrator derivative")?),
                false => None,
            };
            s.position = Some(Position { t, y, f });
        }
        if src.flag("last step")? {
            let (t0, h) = (src.f64("step start")?, src.f64("step size")?);
            let len = <P::Dense as DenseStates<S>>::LEN;
            let mut values = Vec::with_capacity(len);
            for _ in 0..len {
                values.push(src.f64("continuous extension")?);
            }
            // The step ends where the integrator stands.
            let ends_there = s
                .position
                .is_some_and(|p| h > 0.0 && (t0 + h - p.t).abs() <= 1e-12 * p.t.abs().max(1.0));
            if !ends_there {
                return Err(out_of_range());
            }
            s.last = Some(LastStep {
                t0,
                h,
                extension: Extension::Dense(DenseStates::from_values(&values)),
            });
        }
        Ok(s)
    }
}

impl<S: StateVector> Solver<S> {
    /// Writes the kind (1 Dormand-Prince, 2 RK4, 3 Rosenbrock, 4 DOP853;
    /// the format version that brought it is the caller's), then the
    /// settings and memory: Dormand-Prince and Rosenbrock: rtol, atol, the
    /// next step size, the last error, whether the last trial was rejected,
    /// the position (flag; time, state, flag, derivative), the last step
    /// (flag; start, size, its continuous extension); RK4: its step, the
    /// position (flag; time, state).
    pub(crate) fn write(&self, kind: &mut u8, out: &mut dyn Sink) {
        match self {
            Solver::DormandPrince45(s) => {
                *kind = 1;
                s.0.write(out);
            }
            Solver::Rk4(s) => {
                *kind = 2;
                out.f64(s.h);
                out.flag(s.position.is_some());
                if let Some((t, y)) = s.position {
                    out.f64(t);
                    write_state(out, &y);
                }
            }
            Solver::Rosenbrock23(s) => {
                *kind = 3;
                s.0.write(out);
            }
            Solver::Dop853(s) => {
                *kind = 4;
                s.0.write(out);
            }
        }
    }

    /// The integrator [`Solver::write`] wrote, of kind `kind`.
    pub(crate) fn read(kind: u8, src: &mut dyn Source) -> Result<Self, String> {
        match kind {
            1 => Ok(Solver::DormandPrince45(DormandPrince45(
                ErrorControlled::read(src)?,
            ))),
            3 => Ok(Solver::Rosenbrock23(Rosenbrock23(ErrorControlled::read(
                src,
            )?))),
            4 => Ok(Solver::Dop853(Dop853(ErrorControlled::read(src)?))),
            2 => {
                let h = src.f64("step size")?;
                if h <= 0.0 {
                    return Err("the serialized state's fixed step is not > 0".into());
                }
                let mut rk = Rk4::new(h);
                if src.flag("position")? {
                    rk.position = Some((
                        src.f64("integrator time")?,
                        read_state(src, "integrator state")?,
                    ));
                }
                Ok(Solver::Rk4(rk))
            }
            other => Err(format!(
                "the serialized state's solver kind {other} is unknown"
            )),
        }
    }
}
