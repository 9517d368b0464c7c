"""Setuptools set-up of inverter_plant (ament_python): the package, its config files and executables."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'inverter_plant'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        # a system's own design and gains files, in the folder beside it named as its stem
        *[('share/' + package_name + '/' + folder.rstrip('/'), glob(folder + '*.yaml'))
          for folder in sorted(glob('config/*/'))],
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='gfvsi maintainers',
    maintainer_email='maintainers@gfvsi.dev',
    description=(
        'Single-phase grid-feeding VSI with LCL filter and Thevenin grid: '
        'ROS-free plant model and the lockstep plant node.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'plant_node = inverter_plant.plant_node:main',
            'plant_open_loop = inverter_plant.open_loop:main',
        ],
    },
)
