"""Install jointdep_ros as an ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'jointdep_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={PACKAGE: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        ('bin', ['scripts/jointdep']),
        # node parameters (*.yaml), the RViz config and the Foxglove layout of the belief
        (f'share/{PACKAGE}/config', glob('config/*.yaml') + glob('config/*.rviz') + glob('config/*.json')),
        (f'share/{PACKAGE}/launch', glob('launch/*.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='jointdep developers',
    maintainer_email='jointdep-dev@example.org',
    description='The jointdep node graph, the bag tools and the jointdep command.',
    license='MIT',
    entry_points={
        'console_scripts': [
            'jointdep = jointdep_ros.cli.main:main',
            'oracle_node = jointdep_ros.oracle_node:main',
            'human_mover = jointdep_ros.human_mover:main',
            'belief_node = jointdep_ros.belief_node:main',
            'cpd_node = jointdep_ros.cpd_node:main',
            'maxce_node = jointdep_ros.maxce_node:main',
            'proprioception_node = jointdep_ros.proprioception_node:main',
            'arm_mover = jointdep_ros.arm_mover:main',
        ],
    },
)
