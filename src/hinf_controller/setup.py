"""Setuptools set-up of hinf_controller (ament_python): the package, its config files and executables."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'hinf_controller'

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
    description='Robust H-infinity current controller: synthesis toolchain, runtime controller and its presets.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'hinf_design = hinf_controller.design.cli:main',
            'hinf_export_c = hinf_controller.design.export_cli:main',
            'hinf_tune = hinf_controller.design.tune_cli:main',
        ],
        # its controller presets, for gfvsi_common.registry (as any other package registers its own)
        'gfvsi.controllers': ['hinf_controller = hinf_controller.preset:PRESETS'],
    },
)
