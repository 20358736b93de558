"""Turn `pip freeze` output into requirements.txt: drop the ROS wheels' inner egg-info names.

The ROS wheels install a ROS prefix whose Python packages (`rclpy`, `std_msgs`, ...) appear in
`pip freeze` but exist on no index; they are covered by their `ros-*` distributions.
"""

import sys

HEADER = (
    '# Exact pins for every Python dependency of jointdep (ROS 2 Jazzy wheels, colcon, numerics,\n'
    '# simulation, bags, tests). Regenerate with `make freeze` after changing a top-level pin.\n'
)


def main() -> None:
    """Read `pip freeze` on stdin, write the filtered, sorted pins on stdout."""
    pins = [line.strip() for line in sys.stdin if '==' in line]
    names = {pin.split('==')[0].lower().replace('_', '-') for pin in pins}
    keep = [pin for pin in pins
            if not (not (name := pin.split('==')[0].lower().replace('_', '-')).startswith('ros-')
                    and f'ros-{name}' in names)]
    sys.stdout.write(HEADER + '\n'.join(sorted(set(keep), key=str.lower)) + '\n')


if __name__ == '__main__':
    main()
