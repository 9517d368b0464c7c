"""Setuptools set-up of pll_refgen (ament_python): the package, its config files and executables."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'pll_refgen'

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
    description='SOGI-SRF-PLL and the current-reference generator (P/Q set-points to i_ref).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'refgen_node = pll_refgen.refgen_node:main',
        ],
    },
)
