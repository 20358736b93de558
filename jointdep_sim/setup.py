"""Install jointdep_sim as an ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'jointdep_sim'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={PACKAGE: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='jointdep developers',
    maintainer_email='jointdep-dev@example.org',
    description='pybullet furniture with force feedback and the fake PR2 node.',
    license='MIT',
    entry_points={
        'console_scripts': [
            'fake_pr2 = jointdep_sim.fake_pr2:main',
        ],
    },
)
