"""Install jointdep_node as an ament_python package."""

from setuptools import find_packages, setup

PACKAGE = 'jointdep_node'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={PACKAGE: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='jointdep developers',
    maintainer_email='jointdep-dev@example.org',
    description='The rclpy plumbing shared by the jointdep nodes and verbs.',
    license='MIT',
)
