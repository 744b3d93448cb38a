from setuptools import setup

PACKAGE = "tti_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="TTI maintainers",
    maintainer_email="tti-maintainers@example.org",
    description="Shared rclpy helpers of the TTI suite.",
    license="Apache-2.0",
)
