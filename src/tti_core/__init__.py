"""tti_core: the science of the passive UV time-to-intercept suite, without ROS.

Physics (atmosphere, Monte Carlo scattering, sensors, engagements), ring sums, the thesis's
parameter-matching and curve-fitting estimators beside improved ones, and evaluation.
Nothing in this package imports rclpy.
"""
__version__ = "0.1.0"
