"""The planner rollouts' world: clean depth by default, the ZED2i's errors when asked."""

import numpy as np

from localnav_ros.sim.agents import BodyPose, QuadrupedAgent, QuadrupedConfig
from localnav_ros.training.sru.rollout import SimWorld, sample_episodes

HOME_SEED = 100_000  # a validation home


def test_depth_noise_renders_the_zed_errors_and_is_seeded_by_the_home():
    clean, noisy, again = SimWorld(HOME_SEED), SimWorld(HOME_SEED, depth_noise=True), SimWorld(HOME_SEED, depth_noise=True)
    episode = sample_episodes(clean, 1, seed=0)[0]
    T = QuadrupedAgent([clean.navgrid], BodyPose(*episode.start_xy, episode.start_yaw_rad), QuadrupedConfig()).T_map_optical()
    truth, seen = clean.render_depth(T), noisy.render_depth(T)
    assert np.isfinite(truth[:, :2]).any() and np.isnan(seen[:, :2]).all()  # the left band has no stereo match
    both = np.isfinite(truth) & np.isfinite(seen)
    assert both.mean() > 0.5
    error = np.abs(seen[both] - truth[both])
    assert 0.0 < error.mean() and (error <= 5 * 0.0025 * truth[both] ** 2 + 1e-6).all()  # 5 sigma of range-squared noise
    assert np.array_equal(seen, again.render_depth(T), equal_nan=True)
