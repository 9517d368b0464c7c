"""Setuptools set-up of gfvsi_bringup (ament_python): the package, its launch, config and scenario files, scripts."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'gfvsi_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + package_name + '/scenarios', glob('scenarios/*.yaml')),
        ('share/' + package_name + '/feeders', glob('feeders/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='gfvsi maintainers',
    maintainer_email='maintainers@gfvsi.dev',
    description='Runs the gfvsi graph: launch files, scenario files, the scenario runner and the MCAP recorder.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'run_scenario = gfvsi_bringup.run_cli:main',
            'recorder = gfvsi_bringup.recorder:main',
            'record_bag = gfvsi_bringup.recorder:main',
            'recover_bag = gfvsi_bringup.recover:main',
            'composed = gfvsi_bringup.composed:main',
            'controller_node = gfvsi_bringup.controller_node:main',
        ],
    },
)
