//! Where an IK ELM run starts: one posture choice for Table 1, Fig. 9 right and Fig. 9 left
//! through Eq. 7-8, and the one mean posture they average.
//!
//! In a config a start is written as `"training_mean"`, `"family_mean"` (the run's own family),
//! `{"family_mean": "upper"}` (one named family) or `{"posture": [..]}` (rad, one angle per joint).
//!
//! ```
//! use hysteresis_experiments::start::StartPosture;
//! use icub_kinematics::icub::Family;
//! let named: StartPosture = serde_json::from_str(r#"{"family_mean": "lower"}"#).unwrap();
//! assert_eq!(named, StartPosture::FamilyMean(Family::Lower));
//! let own: StartPosture = serde_json::from_str(r#""family_mean""#).unwrap();
//! assert_eq!(own, StartPosture::OwnFamilyMean);
//! assert_eq!(serde_json::to_string(&own).unwrap(), r#""family_mean""#);
//! ```

use std::fmt;

use icub_kinematics::icub::Family;
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use tool_use::ArmDescription;

use crate::ExperimentError;
use crate::robot_data::RobotSample;

/// The posture an IK ELM run starts from.
#[derive(Clone, Debug, PartialEq)]
pub enum StartPosture {
    /// The mean joint vector of all of D2 (the paper does not say; favours neither family).
    TrainingMean,
    /// The mean joint vector of the D2 samples of the run's own family (in Table 1 the
    /// sample's): the start selects the solution branch, as the current posture does on the
    /// robot. A run without a family of its own (a path) must name one.
    OwnFamilyMean,
    /// The mean joint vector of the D2 samples of this family.
    FamilyMean(Family),
    /// A given posture (rad), one angle per joint of the arm.
    Posture(Vec<f64>),
}

impl StartPosture {
    /// The start of a run whose own family is `own` (`None`: the run has none, e.g. a path),
    /// averaged over `train` where the choice is a mean. `field` names the config field in
    /// errors.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] (`field`) for [`StartPosture::OwnFamilyMean`] without a
    /// family, or a mean over no sample; [`ExperimentError::Posture`] for a given posture or a
    /// sample whose length is not the arm's joint count, [`ExperimentError::Config`] for a
    /// non-finite given posture.
    pub fn resolve(
        &self,
        field: &str,
        arm: &ArmDescription,
        train: &[RobotSample],
        own: Option<Family>,
    ) -> Result<Vec<f64>, ExperimentError> {
        let of_family =
            |f: Family| mean_posture(field, arm, train.iter().filter(|s| s.family == f));
        match self {
            Self::Posture(q) => {
                ExperimentError::check_dof(arm, field, q)?;
                if q.iter().any(|v| !v.is_finite()) {
                    return Err(ExperimentError::config(field, "must be finite"));
                }
                Ok(q.clone())
            }
            Self::TrainingMean => mean_posture(field, arm, train.iter()),
            Self::FamilyMean(f) => of_family(*f),
            Self::OwnFamilyMean => match own {
                Some(f) => of_family(f),
                None => Err(ExperimentError::config(
                    field,
                    "this run has no family of its own: name one, e.g. {\"family_mean\": \"lower\"}",
                )),
            },
        }
    }
}

/// The mean joint vector of `samples`, each checked against `arm`.
///
/// # Errors
/// [`ExperimentError::Config`] (`field`) for no sample, [`ExperimentError::Posture`] for a
/// sample whose length is not the arm's joint count.
pub fn mean_posture<'a>(
    field: &str,
    arm: &ArmDescription,
    samples: impl Iterator<Item = &'a RobotSample>,
) -> Result<Vec<f64>, ExperimentError> {
    let mut q = vec![0.0; arm.dof()];
    let mut n = 0usize;
    for s in samples {
        ExperimentError::check_dof(arm, "a D2 sample's joint angles", &s.q)?;
        for (m, v) in q.iter_mut().zip(&s.q) {
            *m += v;
        }
        n += 1;
    }
    if n == 0 {
        return Err(ExperimentError::config(
            field,
            "the training set holds no sample to average for the start posture",
        ));
    }
    Ok(q.into_iter().map(|v| v / n as f64).collect())
}

const NAME: &str = "StartPosture";
const EXPECTED: &str = "\"training_mean\", \"family_mean\", {\"family_mean\": \"upper\" or \
                        \"lower\"} or {\"posture\": [rad, ...]}";

impl Serialize for StartPosture {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::TrainingMean => s.serialize_unit_variant(NAME, 0, "training_mean"),
            Self::OwnFamilyMean => s.serialize_unit_variant(NAME, 1, "family_mean"),
            Self::FamilyMean(f) => s.serialize_newtype_variant(NAME, 2, "family_mean", f),
            Self::Posture(q) => s.serialize_newtype_variant(NAME, 3, "posture", q),
        }
    }
}

impl<'de> Deserialize<'de> for StartPosture {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StartVisitor)
    }
}

struct StartVisitor;

impl<'de> Visitor<'de> for StartVisitor {
    type Value = StartPosture;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "a start posture: {EXPECTED}")
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<StartPosture, E> {
        match v {
            "training_mean" => Ok(StartPosture::TrainingMean),
            "family_mean" => Ok(StartPosture::OwnFamilyMean),
            other => Err(E::custom(format!(
                "unknown start posture `{other}`, expected {EXPECTED}"
            ))),
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<StartPosture, A::Error> {
        let Some(key) = map.next_key::<String>()? else {
            return Err(de::Error::custom(format!(
                "an empty object is no start posture, expected {EXPECTED}"
            )));
        };
        let start = match key.as_str() {
            "family_mean" => StartPosture::FamilyMean(map.next_value()?),
            "posture" => StartPosture::Posture(map.next_value()?),
            other => {
                return Err(de::Error::custom(format!(
                    "unknown start posture `{other}`, expected {EXPECTED}"
                )));
            }
        };
        if map.next_key::<String>()?.is_some() {
            return Err(de::Error::custom(format!(
                "a start posture has one key, expected {EXPECTED}"
            )));
        }
        Ok(start)
    }
}
