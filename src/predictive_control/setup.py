"""Setuptools set-up of predictive_control (ament_python): the controllers and their tuning files."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'predictive_control'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='gfvsi maintainers',
    maintainer_email='maintainers@gfvsi.dev',
    description='Deadbeat and constrained MPC current controllers on the sampled LCL model.',
    license='Apache-2.0',
    entry_points={
        # its presets, for gfvsi_common.registry: registered as any package outside gfvsi registers its own
        'gfvsi.controllers': ['predictive_control = predictive_control.preset:PRESETS'],
    },
)
