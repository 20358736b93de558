"""Install jointdep_core as an ament_python package or with plain pip."""

from setuptools import find_packages, setup

PACKAGE = 'jointdep_core'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={PACKAGE: ['py.typed', 'worlds/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
    ],
    install_requires=['numpy', 'scipy', 'PyYAML'],
    extras_require={'kinematics': ['pin']},
    python_requires='>=3.10',
    zip_safe=True,
    maintainer='jointdep developers',
    maintainer_email='jointdep-dev@example.org',
    description='Joint dependency structures: model, change points, exploration (no ROS).',
    license='MIT',
)
