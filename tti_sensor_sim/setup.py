from glob import glob

from setuptools import setup

PACKAGE = "tti_sensor_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.params.yaml")),  # ROS parameters files
        ("share/" + PACKAGE + "/scenarios", glob("scenarios/*.yaml")),  # scenario files
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="TTI maintainers",
    maintainer_email="tti-maintainers@example.org",
    description="The simulated six-sensor UV imager of the TTI suite.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["uv_imager = tti_sensor_sim.uv_imager:main"]},
)
