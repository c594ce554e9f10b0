//! `prepare` with `model = "reference"`: the models written in place are those made one by
//! one, and a failing preparation reports the first failing step, on any number of threads.

use crate::config::{ControllerConfig, Method, ModelMode};
use crate::error::Error;
use crate::simulate::{prepare, thread_pool};
use crate::{Arm2, Controller};

#[test]
fn models_and_first_error_are_those_of_a_sequential_pass() {
    let sc = super::sin_cos(r#""duration": 8.0"#);
    let n = sc.n_steps();
    let mut config = ControllerConfig::stable(Method::Ditsmpc);
    config.shared.model = ModelMode::Reference;
    let c = Controller::new(Arm2::default(), config.clone()).unwrap();
    let sequential: Vec<_> = (0..n)
        .map(|k| c.reference_model(&sc.reference_at::<2>(k).q).unwrap())
        .collect();
    for threads in [1, 2, 3, 8] {
        let (_, models) = prepare(&c, &sc, &thread_pool(Some(threads)).unwrap()).unwrap();
        assert_eq!(
            models.unwrap().as_slice(),
            sequential.as_slice(),
            "{threads} threads"
        );
    }
    // A `max_condition` that refuses a quarter of the steps, not the first one.
    let mut sorted: Vec<f64> = sequential.iter().map(|m| m.condition).collect();
    sorted.sort_by(f64::total_cmp);
    config.shared.max_condition = sorted[3 * n / 4];
    let refused: Vec<usize> = (0..n)
        .filter(|&k| sequential[k].condition > config.shared.max_condition)
        .collect();
    assert!(refused[0] > 0 && refused.len() > n / 8, "{refused:?}");
    let c = Controller::new(Arm2::default(), config).unwrap();
    for threads in [1, 2, 3, 8] {
        let err = prepare(&c, &sc, &thread_pool(Some(threads)).unwrap()).unwrap_err();
        let Error::Model { message, .. } = err else {
            panic!("{threads} threads: {err:?}");
        };
        assert!(
            message.starts_with(&format!("at reference step {}:", refused[0])),
            "{threads} threads: {message}"
        );
    }
}
