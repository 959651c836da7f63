"""ROS test plumbing: every test on its own domain, discovery limited to this host."""

from ros_helpers import ctx, domain  # noqa: F401  (fixtures)
