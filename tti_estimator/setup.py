from glob import glob

from setuptools import setup

PACKAGE = "tti_estimator"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.params.yaml")),  # ROS parameters files
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="TTI maintainers",
    maintainer_email="tti-maintainers@example.org",
    description="TTI estimator nodes of the TTI suite.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "aoa_rings = tti_estimator.aoa_rings:main",
            "param_match = tti_estimator.param_match:main",
            "curve_fit = tti_estimator.curve_fit:main",
            "fusion = tti_estimator.fusion:main",
            "tracker = tti_estimator.tracker:main",
        ],
    },
)
