from setuptools import find_packages, setup

package_name = 'swarm_pso_node'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={'': ['*.yaml']},
    include_package_data=True,
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Swarm learning maintainers',
    maintainer_email='maintainers@swarm-learning.org',
    description='ROS-free distributed learning library (PSO, OCBA, GA, BA, GWO), the ROS glue every node shares, and the per-robot learner node.',
    license='Apache-2.0',
    entry_points={'console_scripts': ['learner = swarm_pso_node.learner_node:main']},
)
