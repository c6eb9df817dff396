"""Tests of localnav_ros.training."""
