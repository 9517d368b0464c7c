"""Setuptools set-up of pr_baseline (ament_python): the package, its config files and executables."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'pr_baseline'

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
    description=(
        'PR current controller with harmonic compensators and PCC voltage feed-forward: design helper, runtime '
        'controller and its presets.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'pr_design = pr_baseline.design_cli:main',
        ],
        # its controller presets, for gfvsi_common.registry (as any other package registers its own)
        'gfvsi.controllers': ['pr_baseline = pr_baseline.preset:PRESETS'],
    },
)
