"""Observation / ObservationBuffer: float32 cloud transform (tf2_sensor_msgs), origin, height filter,
persistence, staleness (observation_buffer.cpp)."""

import numpy as np
import pytest

from costmap_2d_py.host import InMemoryHost, StaticTransforms, Transform
from costmap_2d_py.observation import Observation, ObservationBuffer, transform_cloud

# (quaternion xyzw, translation, point (float32 hex), Eigen's result (float32 hex)): computed by
# tf2_sensor_msgs' doTransform arithmetic (Eigen 3.4, Translation3f * Quaternionf applied to a
# Vector3f, g++ -O3). For each, a float64 computation rounded to float32 gives another answer,
# and so do the sum orders t + (a + (b + c)) and ((t + a) + b) + c.
EIGEN_CASES = [
    ((0.41862414709779416, -0.592900731479004, -0.12637229252700619, -0.6762045472782441),
     (-14.24343797279489, -16.233103391527525, 1.2064517472284493),
     ("-0x1.1378bep+1", "0x1.5d76cep+3", "-0x1.e32d46p+3"),
     ("-0x1.04e34ep+5", "-0x1.39973cp+4", "-0x1.27d95p-1")),
    ((0.9629484510584108, -0.1954223397953256, 0.17793451010470665, -0.05366283468962415),
     (-11.532334203366313, 4.287255393888248, -0.27696475406549936),
     ("-0x1.29193cp+2", "0x1.abc93cp+2", "-0x1.ae2f9ep+1"),
     ("-0x1.322ddep+4", "-0x1.01698p-3", "0x1.9ef4b4p-3")),
    ((-0.09706960526974626, -0.6053887400590652, -0.6311385021319867, 0.4751275157987225),
     (-0.899627917852829, -2.2625603443673086, 19.817951643973558),
     ("0x1.e61814p+1", "0x1.30bdb6p+2", "0x1.893cc4p+1"),
     ("-0x1.c5f5b4p-1", "-0x1.2b3044p-1", "0x1.a6e054p+4")),
    ((-0.8332281350258133, -0.2514740088864522, 0.4448255814494295, 0.21123896407660844),
     (-4.179589911111002, 17.294429604696234, 9.625824086956808),
     ("-0x1.597106p+3", "0x1.2a2fa2p+0", "-0x1.e1786ap+3"),
     ("0x1.d785ecp+1", "0x1.f9789p+2", "0x1.78f35p+4")),
    ((0.4188593914313525, -0.386427681929246, -0.5937492221609242, 0.5680601359291497),
     (-1.1184582963256027, -15.47554800671866, 7.697562911912897),
     ("-0x1.dd26dap+3", "0x1.19c61ep+3", "0x1.0c36bcp+2"),
     ("-0x1.e5d91cp+0", "-0x1.2770fp+0", "0x1.2447dp+4")),
    ((-0.837095229156913, -0.33828958500000406, -0.3986518846656764, -0.16096089231786798),
     (-13.576889593696333, 14.068611774937082, -0.5655232501169927),
     ("-0x1.0ba1d6p+3", "0x1.98271cp+3", "-0x1.6d2a08p+1"),
     ("-0x1.bfdc52p+3", "-0x1.d55c4p-1", "0x1.b82efp+1")),
]


def _hex3(values):
    return np.array([float.fromhex(v) for v in values], dtype=np.float32)


@pytest.mark.parametrize("quaternion, translation, point, expected", EIGEN_CASES)
def test_cloud_transform_is_tf2_sensor_msgs_float32_arithmetic(quaternion, translation, point, expected):
    transform = Transform.from_quaternion(translation, quaternion)
    out = transform_cloud(_hex3(point).reshape(1, 3), transform)
    assert out.dtype == np.float32
    assert out[0].view(np.uint32).tolist() == _hex3(expected).view(np.uint32).tolist()
    # and not what float64 arithmetic would give
    double = (transform.rotation @ _hex3(point).astype(np.float64) + transform.translation).astype(np.float32)
    assert double.tolist() != out[0].tolist()


def test_transform_without_quaternion_derives_it_from_the_matrix():
    quaternion, translation, point, expected = EIGEN_CASES[0]
    with_q = Transform.from_quaternion(translation, quaternion)
    without_q = Transform(with_q.rotation, with_q.translation)
    assert without_q.quaternion is None
    derived = without_q.get_quaternion()
    # the derived quaternion may be the negated one; both are the same rotation
    sign = 1.0 if derived[3] * quaternion[3] > 0 else -1.0
    assert [sign * v for v in derived] == pytest.approx(quaternion, abs=1e-15)


# -- ObservationBuffer ---------------------------------------------------------------------------
def make_buffer(keep=0.0, rate=0.0, min_h=0.0, max_h=2.0, sensor_frame="", now=100.0, transforms=None):
    if transforms is None:
        transforms = StaticTransforms()
        transforms.set("odom", "base_link", (1.0, 2.0, 0.0), yaw=0.5)
        transforms.set("base_link", "laser", (0.25, 0.0, 0.15))
        transforms.set("base_link", "cam", (0.1, 0.0, 0.9),
                       quaternion=(0.0, 0.1045284632676535, 0.0, 0.9945218953682733))
    host = InMemoryHost("/node", transforms=transforms, now=now)
    buffer = ObservationBuffer("/scan", keep, rate, min_h, max_h, 2.5, 3.0, host, "odom", sensor_frame, 0.2)
    return host, buffer


def test_origin_and_cloud_in_the_global_frame():
    host, buffer = make_buffer()
    pts = np.array([[1.0, 0.5, 0.0], [2.0, -1.0, 0.0]], dtype=np.float32)
    assert buffer.buffer_cloud(pts, "laser", 99.5)
    (obs,) = buffer.get_observations()
    tf = host.transforms.lookup_transform("odom", "laser", 99.5)
    assert obs.origin.dtype == np.float64
    assert obs.origin.tolist() == tf.translation.tolist()
    assert np.array_equal(obs.cloud, transform_cloud(pts, tf))
    assert np.allclose(obs.cloud, pts.astype(np.float64) @ tf.rotation.T + tf.translation, rtol=0, atol=1e-5)
    assert (obs.obstacle_range, obs.raytrace_range) == (2.5, 3.0)
    assert obs.stamp_nsec == 99500000000 and obs.frame_id == "odom"


def test_sensor_frame_sets_the_origin():
    host, buffer = make_buffer(sensor_frame="base_link")
    buffer.buffer_cloud(np.array([[1.0, 0.0, 0.0]], dtype=np.float32), "laser", 99.5)
    (obs,) = buffer.get_observations()
    assert obs.origin.tolist() == [1.0, 2.0, 0.0]


def test_height_filter_compares_float32_z_with_double_thresholds():
    z32 = float(np.float32(0.1))  # 0.10000000149...
    assert z32 > 0.1
    pts = np.array([[0.0, 0.0, 0.1], [1.0, 0.0, 0.05], [2.0, 0.0, 0.0], [3.0, 0.0, float("nan")],
                    [4.0, 0.0, -0.01]], dtype=np.float32)
    # the frame is the global frame: an identity transform
    host, buffer = make_buffer(min_h=0.0, max_h=0.1)
    buffer.buffer_cloud(pts, "odom", 99.0)
    (obs,) = buffer.get_observations()
    # float32(0.1) > 0.1 is dropped; 0.0 == min is kept; NaN and below min dropped
    assert obs.cloud[:, 0].tolist() == [1.0, 2.0]
    host, buffer = make_buffer(min_h=0.1, max_h=2.0)
    buffer.buffer_cloud(pts, "odom", 99.0)
    assert buffer.get_observations()[0].cloud[:, 0].tolist() == [0.0]


def test_empty_cloud_still_makes_an_observation():
    host, buffer = make_buffer()
    assert buffer.buffer_cloud(np.zeros((0, 3), dtype=np.float32), "laser", 99.0)
    (obs,) = buffer.get_observations()
    assert obs.cloud.shape == (0, 3)


def test_keep_time_zero_keeps_only_the_newest():
    host, buffer = make_buffer(keep=0.0)
    for k in range(3):
        buffer.buffer_cloud(np.array([[float(k), 0.0, 0.0]], dtype=np.float32), "odom", 99.0 + k)
    obs = buffer.get_observations()
    assert len(obs) == 1 and obs[0].cloud[0, 0] == 2.0


def test_persistence_drops_observations_older_than_keep_time_before_last_update():
    host, buffer = make_buffer(keep=1.0, now=10.0)
    for stamp in (8.5, 9.0, 9.5):
        buffer.buffer_cloud(np.array([[stamp, 0.0, 0.0]], dtype=np.float32), "odom", stamp)
    # last_updated = 10.0: 8.5 is 1.5 s old (> 1.0) -> gone; 9.0 is exactly 1.0 s old -> kept
    assert [o.stamp for o in buffer.get_observations()] == [9.5, 9.0]
    # time passing does not purge: only a new cloud moves last_updated
    host.set_time(50.0)
    assert len(buffer.get_observations()) == 2
    buffer.buffer_cloud(np.zeros((0, 3), dtype=np.float32), "odom", 49.5)
    assert [o.stamp for o in buffer.get_observations()] == [49.5]


def test_is_current_and_its_warning():
    host, buffer = make_buffer(rate=0.5, now=10.0)
    assert buffer.is_current()
    host.set_time(10.5)
    assert buffer.is_current()  # <=
    host.set_time(10.75)
    assert not buffer.is_current()
    assert host.messages("warn") == [
        "The /scan observation buffer has not been updated for 0.75 seconds, and it should be updated every "
        "0.50 seconds."]
    assert not buffer.is_current()
    assert len(host.messages("warn")) == 2  # once per check, as the reference
    buffer.buffer_cloud(np.zeros((0, 3), dtype=np.float32), "odom", 10.7)
    assert buffer.is_current()
    host.set_time(20.0)
    buffer.reset_last_updated()
    assert buffer.is_current() and buffer.last_updated == 20.0


def test_expected_update_rate_zero_is_always_current():
    host, buffer = make_buffer(rate=0.0, now=0.0)
    host.set_time(1e6)
    assert buffer.is_current() and host.messages("warn") == []


def test_transform_failure_drops_the_cloud_with_the_reference_error():
    host, buffer = make_buffer(now=5.0)
    host.set_time(6.0)
    assert not buffer.buffer_cloud(np.ones((2, 3), dtype=np.float32), "nowhere", 5.5)
    assert buffer.get_observations() == []
    assert buffer.last_updated == 5.0
    (text,) = host.messages("error")
    assert text.startswith("TF Exception that should never happen for sensor frame: , cloud frame: nowhere, ")


def test_observation_defaults_and_shapes():
    obs = Observation()
    assert obs.origin.tolist() == [0.0, 0.0, 0.0] and obs.cloud.shape == (0, 3)
    assert (obs.obstacle_range, obs.raytrace_range) == (0.0, 0.0)
    obs = Observation((1, 2, 3), [[1.0, 2.0, 3.0]], 100.0, 100.0)
    assert obs.cloud.dtype == np.float32 and obs.origin.dtype == np.float64
    with pytest.raises(ValueError):
        Observation((0, 0, 0), np.zeros((3, 2)))
    assert Observation(stamp=5).stamp_nsec == 5000000000
    assert Observation(stamp_nsec=5).stamp_nsec == 5
    host, buffer = make_buffer()
    with pytest.raises(ValueError):
        buffer.buffer_cloud(np.zeros((4,), dtype=np.float32), "odom", 1.0)


def test_set_global_frame_moves_the_buffered_observations():
    host, buffer = make_buffer()
    buffer.buffer_cloud(np.array([[1.0, 0.0, 0.0]], dtype=np.float32), "laser", 99.0)
    before = buffer.get_observations()[0].cloud.copy()
    assert buffer.set_global_frame("base_link")
    (obs,) = buffer.get_observations()
    assert obs.frame_id == "base_link" and buffer.global_frame == "base_link"
    assert obs.origin.tolist() == pytest.approx([0.25, 0.0, 0.15], abs=1e-12)
    assert np.allclose(obs.cloud, [[1.25, 0.0, 0.15]], rtol=0, atol=1e-5)
    assert not np.array_equal(before, obs.cloud)
    assert not buffer.set_global_frame("unknown_frame")
    assert host.messages("error")[-1].startswith("Transform between unknown_frame and base_link with tolerance 0.20")


def test_min_ranges_default_to_zero_and_are_passed_to_each_observation():
    host, buffer = make_buffer()
    assert (buffer.obstacle_min_range, buffer.raytrace_min_range) == (0.0, 0.0)
    assert buffer.buffer_cloud(np.array([[1.0, 0.0, 0.1]], dtype=np.float32), "laser", 100.0)
    assert (buffer.observation_list[0].obstacle_min_range, buffer.observation_list[0].raytrace_min_range) == (0.0, 0.0)
    near = ObservationBuffer("/scan", 0.0, 0.0, 0.0, 2.0, 2.5, 3.0, host, "odom", "", 0.2,
                             obstacle_min_range=0.3, raytrace_min_range=0.6)
    assert near.buffer_cloud(np.array([[1.0, 0.0, 0.1]], dtype=np.float32), "laser", 100.0)
    observation = near.get_observations()[0]
    assert (observation.obstacle_range, observation.raytrace_range) == (2.5, 3.0)
    assert (observation.obstacle_min_range, observation.raytrace_min_range) == (0.3, 0.6)
