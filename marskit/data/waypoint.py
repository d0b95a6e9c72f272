"""The D4RL-style waypoint controller for gymnasium-robotics PointMaze.

As in D4RL's maze2d data: a shortest path over the free cells of the maze grid to the goal's cell,
a PD controller that steers through the cell centres and finally to the goal, and Gaussian action
noise. The controller reads the flat observation [x, y, vx, vy, goal_x, goal_y].
"""

from __future__ import annotations

from collections import deque

import gymnasium as gym
import numpy as np

from marskit.errors import CompatibilityError

P_GAIN = 10.0  # D4RL's gains
D_GAIN = -1.0
NOISE_STD = 0.5  # D4RL's "noisy" maze2d datasets
REACHED = 0.2  # distance at which a cell-centre waypoint counts as passed


class MazeGrid:
    """Free cells of a maze map and breadth-first shortest paths between them."""

    def __init__(self, maze: object) -> None:
        self.maze = maze
        self.free = np.array([[cell != 1 for cell in row] for row in maze.maze_map])  # type: ignore[attr-defined]

    def cell_of(self, xy: np.ndarray) -> tuple[int, int]:
        row, col = self.maze.cell_xy_to_rowcol(xy)  # type: ignore[attr-defined]
        rows, cols = self.free.shape
        return int(np.clip(row, 0, rows - 1)), int(np.clip(col, 0, cols - 1))

    def centre(self, cell: tuple[int, int]) -> np.ndarray:
        return np.asarray(self.maze.cell_rowcol_to_xy(np.array(cell)), dtype=np.float64)  # type: ignore[attr-defined]

    def path(self, start: tuple[int, int], goal: tuple[int, int]) -> list[tuple[int, int]]:
        """Cells from `start` to `goal` inclusive (just [start] if the goal is unreachable)."""
        previous: dict[tuple[int, int], tuple[int, int] | None] = {start: None}
        frontier = deque([start])
        while frontier:
            cell = frontier.popleft()
            if cell == goal:
                break
            for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                nxt = (cell[0] + dr, cell[1] + dc)
                if self._is_free(nxt) and nxt not in previous:
                    previous[nxt] = cell
                    frontier.append(nxt)
        if goal not in previous:
            return [start]
        path = [goal]
        while (before := previous[path[-1]]) is not None:
            path.append(before)
        return path[::-1]

    def _is_free(self, cell: tuple[int, int]) -> bool:
        rows, cols = self.free.shape
        return 0 <= cell[0] < rows and 0 <= cell[1] < cols and bool(self.free[cell])


class WaypointPolicy:
    """PD control through the planned cell centres to the goal, plus N(0, NOISE_STD) noise."""

    def __init__(self, env: gym.Env, rng: np.random.Generator, noise_std: float = NOISE_STD):
        maze = getattr(env.unwrapped, "maze", None)
        if maze is None or env.observation_space.shape != (6,):
            raise CompatibilityError(
                "the waypoint policy needs a PointMaze_* environment (a maze and flat 6-d observations)"
            )
        space = env.action_space
        assert isinstance(space, gym.spaces.Box)
        self.grid = MazeGrid(maze)
        self.rng = rng
        self.noise_std = noise_std
        self.low = space.low.astype(np.float32)
        self.high = space.high.astype(np.float32)
        self._goal = np.full(2, np.nan)
        self._waypoints: list[np.ndarray] = []
        self._cells: list[tuple[int, int]] = []

    def reset(self, observation: np.ndarray) -> None:
        self._goal = np.full(2, np.nan)

    def _plan(self, position: np.ndarray, goal: np.ndarray) -> None:
        # cells[0] is the cell being left and waypoints[0] lies in cells[1]; the start cell's centre
        # is skipped because heading straight for the next cell does not clip a wall.
        self._cells = self.grid.path(self.grid.cell_of(position), self.grid.cell_of(goal))
        self._waypoints = [self.grid.centre(c) for c in self._cells[1:-1]] + [goal.copy()]
        self._goal = goal.copy()

    def target(self, position: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The point the controller steers to now (re-planning on a new goal or when knocked off)."""
        if not np.allclose(goal, self._goal) or self.grid.cell_of(position) not in self._cells:
            self._plan(position, goal)
        while len(self._waypoints) > 1 and np.linalg.norm(self._waypoints[0] - position) < REACHED:
            self._waypoints.pop(0)
            self._cells.pop(0)
        return self._waypoints[0]

    def act(self, observation: np.ndarray) -> np.ndarray:
        position, velocity, goal = observation[0:2], observation[2:4], observation[4:6]
        action = P_GAIN * (self.target(position, goal) - position) + D_GAIN * velocity
        action = action + self.rng.normal(0.0, self.noise_std, size=action.shape)
        return np.clip(action.astype(np.float32), self.low, self.high)
