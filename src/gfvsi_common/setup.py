"""Setuptools set-up of gfvsi_common (ament_python): the package, package.xml and its ament index entry."""

from setuptools import find_packages, setup

package_name = 'gfvsi_common'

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
    description=('Shared node infrastructure of gfvsi: lockstep loop, controller protocol, registry and node base, '
                 'config helpers, errors.'),
    license='Apache-2.0',
)
