"""Setuptools set-up of gfvsi_testing (ament_python): the package and its test-only node executables."""

from setuptools import find_packages, setup

package_name = 'gfvsi_testing'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='gfvsi maintainers',
    maintainer_email='maintainers@gfvsi.dev',
    description='Test-only nodes of gfvsi (a proportional controller, a ping-pong probe): not part of the product.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'proportional_controller = gfvsi_testing.proportional_controller:main',
            'pingpong_echo = gfvsi_testing.pingpong:echo',
        ],
    },
)
