"""swivel-client: a Python client of swivel, the planning service for 7-axis SRS arms.

    from swivel_client import DOWN, Client, lin, ptp

    with Client("http://127.0.0.1:8080") as c:
        plan = c.sequence(start=[0, 0.5, 0, -1.0, 0, 0.8, 0], robot="iiwa14",
                          segments=[ptp({"position": [0.5, 0, 0.4], "quaternion": DOWN}),
                                    lin({"position": [0.5, 0, 0.3], "quaternion": DOWN})])
        print(plan.duration, plan.joints.shape)
"""

from .client import AsyncClient, Client
from .convert import circ, lin, ptp
from .errors import PlanningError
from .results import CSV_COLUMNS, FkResult, IkResult, IkSolution, Plan, Quaternion, Waypoint
from .stream import AsyncPlanStream, PlanStream

#: The TCP pointing straight down (a half turn about y), as a quaternion.
DOWN = {"w": 0.0, "x": 0.0, "y": 1.0, "z": 0.0}

__all__ = [
    "AsyncClient",
    "AsyncPlanStream",
    "CSV_COLUMNS",
    "Client",
    "DOWN",
    "FkResult",
    "IkResult",
    "IkSolution",
    "Plan",
    "PlanStream",
    "PlanningError",
    "Quaternion",
    "Waypoint",
    "circ",
    "lin",
    "ptp",
]
__version__ = "0.1.0"
