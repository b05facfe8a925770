from glob import glob

from setuptools import find_packages, setup

package_name = 'swarm_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Swarm learning maintainers',
    maintainer_email='maintainers@swarm-learning.org',
    description='Bring-up and tools: the process description, launcher, launch files, sweeps, '
                'reports, benches and the ros2-style command line.',
    license='Apache-2.0',
)
