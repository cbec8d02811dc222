"""A robot's memory plan, seen from the host: the budget report, its diff and replay, capacity, scale.

- ``report``: the ``BudgetReport`` of a placed plan and its table / JSON forms;
- ``diff``: the difference of two saved JSON budget reports;
- ``replay``: a recorded run's in-use bytes, replayed from its trace's memory events;
- ``capacity``: how many more skills a robot's budget holds;
- ``scale``: a robot config with more instances of its skills.

The plan itself (``tinydsm.model.agent.plan_allocations``), its sizing and its placement
(``tinydsm.model.memory``) are the model's: the firmware takes them as generated constants.
"""
