"""Does filtering the noisy sensors with the robot's own odometry keep π-STAM's reward under the reality gap?

Sensor noise acts on the state π reads: each factor alone costs little, but together with the world's other
factors the learned π loses more than the sum. ``Config.sensor_filter`` "ball" (the ball's estimates) or "all"
(every noisy feature; ``pistam.env.estimator``) fuses each filtered feature with what the commands sent predict,
weighed by the sensors' noise level and the odometry's own error. It changes nothing without sensor noise, so
training is the same: this trains π-STAM (``Config()``'s training) once per development training seed and runs its
π_N and the scripted controller from the development trial seeds clean, under each noise factor alone, under the
sensing factors together and under all realistic factors together, with each setting. The held-out seeds are not
touched here.

    python studies/sensor_filter.py [--seeds 0,1] [--trials 20] [--save] [--trial-table FILE]
"""

from __future__ import annotations

from latency_compensation import study_main  # the same folder

from pistam.config_checks import SENSOR_FILTERS
from pistam.env.perturbations import FACTORS, GROUPS, Perturbation

TITLE = "Sensor filter"
QUESTION = (
    "Does a Kalman filter over the noisy features, predicting with the robot's odometry, raise π-STAM's π_3 "
    "reward under all realistic factors together, without costing it anything clean?"
)
CONCLUSION = (
    "On the development seeds, yes for the reward: filtering every noisy feature (`sensor_filter = 'all'`) raises"
    " π-STAM's π_3 reward under all realistic factors together, under the sensing factors together and under ball"
    " noise alone, at a few fewer handovers under all factors than without it; filtering the ball's estimates alone"
    " (`'ball'`) does as much for the reward under all factors and a little less for the handovers and under angle"
    " noise. It brings the scripted controller under all factors up to the line it missed without it. Without sensor"
    " noise it changes nothing, to the bit. The held-out seeds' numbers for `'all'` are on the results page."
)
CAPTION = "π-STAM's π_3 and the scripted controller with and without the sensor filter: IQM [95 % CI], mean, handovers"
SUITE = (
    ("clean", "clean", Perturbation()),
    *((f, "realistic", Perturbation.at("realistic", (f,))) for f in ("position_noise", "angle_noise", "ball_noise")),
    ("sensing", "realistic", Perturbation.at("realistic", GROUPS["sensing"])),
    ("all", "realistic", Perturbation.at("realistic", FACTORS)),
)
"""The conditions: clean, each noise factor alone, the sensing factors together, every factor, all realistic."""


def main() -> None:
    texts = dict(title=TITLE, question=QUESTION, conclusion=CONCLUSION, caption=CAPTION)
    study_main(__doc__, "sensor-filter", "filter", texts, base={}, field="sensor_filter", values=SENSOR_FILTERS,
               suite=SUITE)  # fmt: skip


if __name__ == "__main__":
    main()
