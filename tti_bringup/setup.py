from glob import glob

from setuptools import setup

PACKAGE = "tti_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.params.yaml")),  # ROS parameters files
        ("share/" + PACKAGE + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="TTI maintainers",
    maintainer_email="tti-maintainers@example.org",
    description="Pipeline runner, demo, and record / play / echo tools of the TTI suite.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "record = tti_bringup.record:main",
            "play = tti_bringup.play:main",
            "echo = tti_bringup.echo:main",
            "bag_info = tti_bringup.bag_info:main",
            "bag_recover = tti_bringup.bag_recover:main",
            "pipeline = tti_bringup.pipeline:main",
            "demo = tti_bringup.demo:main",
            "reference_bags = tti_bringup.reference_bags:main",
        ],
    },
)
