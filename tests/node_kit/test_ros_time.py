"""node_kit.ros_time.feed_time_ns: when a stamped message meets the model."""
from __future__ import annotations

from node_kit.ros_time import FUTURE_STAMP_NS, feed_time_ns

NOW = 50_000_000_000  # 50 s


def test_an_unstamped_message_is_fed_at_its_arrival_without_a_word():
    assert feed_time_ns("/u", 0, NOW) == (NOW, None)


def test_a_stamp_within_a_second_either_way_is_the_samples_time():
    for stamp in (NOW - FUTURE_STAMP_NS, NOW - 3_000_000, NOW, NOW + FUTURE_STAMP_NS):
        assert feed_time_ns("/u", stamp, NOW) == (stamp, None)


def test_a_stamp_of_another_clock_is_fed_at_arrival_and_said_with_its_distance():
    at, warning = feed_time_ns("/u", NOW + 2_500_000_000, NOW)
    assert at == NOW and warning is not None
    assert warning.startswith("/u: stamped 2.500 s after ROS time") and "/use_sim_time" in warning
    at, warning = feed_time_ns("/v", 1_000, NOW)  # wall-clock-ish stamps from long ago
    assert at == NOW and warning is not None and "before ROS time" in warning
