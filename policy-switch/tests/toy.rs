//! The switching engine on toy processes whose optimal switching is known analytically.

use policy_switch::{estimate, rollout, switch, Mdp, Step, StreamKey, SwitchConfig, SwitchError};
use rand::Rng;

/// State x; policy 0 adds 3, policy 1 doubles; the value is the final x after 3 stages.
/// From x = 1: "add" alone gives 10, "double" alone 8, and the optimal sequence is
/// add → double → double = 16, which policy switching finds: at x = 1 it compares 10 and 8
/// (add), at x = 4 it compares 10 and 16 (double), at x = 8 it compares 11 and 16 (double).
/// With `noise`, every stage adds a standard-uniform draw times `noise`.
struct AddOrDouble {
    noise: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct S {
    x: f64,
    stage: usize,
}

impl Mdp for AddOrDouble {
    type State = S;
    type Worker = ();
    type Record = f64;

    fn new_worker(&self) -> Result<(), SwitchError> {
        Ok(())
    }
    fn n_policies(&self) -> usize {
        2
    }
    fn policy_name(&self, p: usize) -> String {
        ["add", "double"][p].into()
    }
    fn horizon(&self) -> usize {
        3
    }
    fn stage(&self, s: &S) -> usize {
        s.stage
    }
    fn is_terminal(&self, _: &S) -> bool {
        false
    }
    fn is_stochastic(&self) -> bool {
        self.noise > 0.0
    }
    fn advance(
        &self,
        _: &mut (),
        s: &S,
        p: usize,
        stream: Option<StreamKey>,
    ) -> Result<Step<S, f64>, SwitchError> {
        let mut x = if p == 0 { s.x + 3.0 } else { s.x * 2.0 };
        if let Some(key) = stream.filter(|_| self.noise > 0.0) {
            x += self.noise * key.rng(s.stage).gen::<f64>();
        }
        Ok(Step::Advanced(
            Box::new(S {
                x,
                stage: s.stage + 1,
            }),
            x,
        ))
    }
    fn value(&self, s0: &S, records: &[f64]) -> f64 {
        records.last().copied().unwrap_or(s0.x)
    }
}

const S0: S = S { x: 1.0, stage: 0 };

#[test]
fn single_policies_have_their_closed_form_values() {
    let m = AddOrDouble { noise: 0.0 };
    assert_eq!(rollout(&m, &mut (), &S0, 0, None).unwrap().value, 10.0);
    assert_eq!(rollout(&m, &mut (), &S0, 1, None).unwrap().value, 8.0);
}

#[test]
fn switching_finds_the_optimal_sequence() {
    let m = AddOrDouble { noise: 0.0 };
    let run = switch(&m, &mut (), &S0, &[0, 1], &SwitchConfig::default()).unwrap();
    assert_eq!(run.path, ["add", "double", "double"]);
    assert_eq!(run.value, 16.0);
    // Theorem 1: at least as good as every single policy.
    for p in 0..2 {
        let single = switch(&m, &mut (), &S0, &[p], &SwitchConfig::default()).unwrap();
        assert!(run.value >= single.value);
    }
    // The estimates at the first decision are the base policies' exact values.
    let means: Vec<f64> = run.decisions[0].estimates.iter().map(|e| e.mean).collect();
    assert_eq!(means, [10.0, 8.0]);
}

#[test]
fn deterministic_processes_use_one_rollout() {
    let m = AddOrDouble { noise: 0.0 };
    let est = estimate(&m, &S0, &[0, 1], 32, 7).unwrap();
    assert!(est.iter().all(|e| e.rollouts == 1 && e.std == 0.0));
}

#[test]
fn stochastic_estimates_are_identical_at_any_thread_count() {
    let m = AddOrDouble { noise: 0.5 };
    let cfg = SwitchConfig {
        rollouts: 16,
        seed: 42,
        ..Default::default()
    };
    let run_in = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| switch(&m, &mut (), &S0, &[0, 1], &cfg).unwrap())
    };
    let (a, b) = (run_in(1), run_in(2));
    assert_eq!(a, b);
    assert_eq!(a.decisions[0].estimates[0].rollouts, 16);
    assert!(a.decisions[0].estimates[0].std > 0.0);
    // The noise (< 0.5 per stage) is too small to change the optimal path.
    assert_eq!(a.path, ["add", "double", "double"]);
}

#[test]
fn known_first_estimates_give_the_same_run() {
    use policy_switch::{switch_from, Estimate};
    let m = AddOrDouble { noise: 0.0 };
    let cfg = SwitchConfig::default();
    let known: Vec<Estimate> = (0..2)
        .map(|p| {
            let r = rollout(&m, &mut (), &S0, p, None).unwrap();
            Estimate {
                policy: m.policy_name(p),
                mean: r.value,
                std: 0.0,
                rollouts: 1,
            }
        })
        .collect();
    let a = switch(&m, &mut (), &S0, &[0, 1], &cfg).unwrap();
    let b = switch_from(&m, &mut (), &S0, &[0, 1], &cfg, Some(known.clone())).unwrap();
    assert_eq!(a, b);
    assert!(switch_from(&m, &mut (), &S0, &[0], &cfg, Some(known)).is_err());
}

/// A process with a band: a state with x ≥ 5 needs no action, and an idle stage lets x
/// drift down by 2 (protection alone). Policy 0 ("raise") adds 3, policy 1 ("jump") sets
/// x to 6 but only once (then it has no action left). The value is the final x.
struct Drift;

#[derive(Clone, Copy, Debug, PartialEq)]
struct D {
    x: f64,
    stage: usize,
    jumped: bool,
}

impl Mdp for Drift {
    type State = D;
    type Worker = ();
    type Record = (Option<usize>, f64);

    fn new_worker(&self) -> Result<(), SwitchError> {
        Ok(())
    }
    fn n_policies(&self) -> usize {
        2
    }
    fn policy_name(&self, p: usize) -> String {
        ["raise", "jump"][p].into()
    }
    fn horizon(&self) -> usize {
        4
    }
    fn stage(&self, s: &D) -> usize {
        s.stage
    }
    fn is_terminal(&self, _: &D) -> bool {
        false
    }
    fn is_stochastic(&self) -> bool {
        false
    }
    fn needs_action(&self, s: &D) -> bool {
        s.x < 5.0
    }
    fn advance(
        &self,
        _: &mut (),
        s: &D,
        p: usize,
        _: Option<StreamKey>,
    ) -> Result<Step<D, (Option<usize>, f64)>, SwitchError> {
        let (x, jumped) = match p {
            0 => (s.x + 3.0, s.jumped),
            _ if s.jumped => return Ok(Step::Unavailable),
            _ => (6.0, true),
        };
        let next = D {
            x,
            stage: s.stage + 1,
            jumped,
        };
        Ok(Step::Advanced(Box::new(next), (Some(p), x)))
    }
    fn idle(
        &self,
        _: &mut (),
        s: &D,
        _: Option<StreamKey>,
    ) -> Result<Step<D, (Option<usize>, f64)>, SwitchError> {
        let next = D {
            x: s.x - 2.0,
            stage: s.stage + 1,
            ..*s
        };
        Ok(Step::Advanced(Box::new(next), (None, next.x)))
    }
    fn value(&self, s0: &D, records: &[(Option<usize>, f64)]) -> f64 {
        records.last().map_or(s0.x, |r| r.1)
    }
    fn record_policy(&self, r: &(Option<usize>, f64)) -> Option<String> {
        Some(r.0.map_or("none".into(), |p| self.policy_name(p)))
    }
}

#[test]
fn rollouts_run_to_the_horizon_and_act_again_when_the_band_breaks_again() {
    let s0 = D {
        x: 4.0,
        stage: 0,
        jumped: false,
    };
    // raise: 4 → 7 (holds) → 5 idle (holds) → 3 idle (broken) → 6 raise.
    let r = rollout(&Drift, &mut (), &s0, 0, None).unwrap();
    let path: Vec<Option<usize>> = r.stages.iter().map(|s| s.0).collect();
    assert_eq!(path, [Some(0), None, None, Some(0)]);
    assert_eq!(r.value, 6.0);
    // jump: 4 → 6 → 4 idle → (no action left) 2 idle → 0 idle: still to the horizon.
    let r = rollout(&Drift, &mut (), &s0, 1, None).unwrap();
    assert_eq!(r.stages.len(), 4);
    assert_eq!(r.value, 0.0);
    // Switching records `none` for the idle stages and re-decides when the band breaks.
    let run = switch(&Drift, &mut (), &s0, &[0, 1], &SwitchConfig::default()).unwrap();
    assert_eq!(run.path, ["raise", "none", "none", "raise"]);
    assert_eq!(run.decisions.len(), 2);
    assert_eq!(run.decisions[1].stage, 3);
}

#[test]
fn switching_from_known_rollouts_equals_switching() {
    use policy_switch::{rollout_states, switch_known};
    let cfg = SwitchConfig::default();
    let d0 = D {
        x: 4.0,
        stage: 0,
        jumped: false,
    };
    let known: Vec<_> = (0..2)
        .map(|p| rollout_states(&Drift, &mut (), &d0, p, None).unwrap())
        .collect();
    let a = switch(&Drift, &mut (), &d0, &[0, 1], &cfg).unwrap();
    let b = switch_known(&Drift, &mut (), &d0, &[0, 1], &cfg, &known).unwrap();
    assert_eq!(a, b);
    let m = AddOrDouble { noise: 0.0 };
    let known: Vec<_> = (0..2)
        .map(|p| rollout_states(&m, &mut (), &S0, p, None).unwrap())
        .collect();
    let a = switch(&m, &mut (), &S0, &[0, 1], &cfg).unwrap();
    let b = switch_known(&m, &mut (), &S0, &[0, 1], &cfg, &known).unwrap();
    assert_eq!(a, b);
    assert!(switch_known(
        &AddOrDouble { noise: 0.5 },
        &mut (),
        &S0,
        &[0, 1],
        &cfg,
        &known
    )
    .is_err());
}
