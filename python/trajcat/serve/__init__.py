"""Client of a trajcat policy server (``trajcat serve``; docs/serving.md).

    from trajcat.serve import PolicyClient, ActionQueue
    client = PolicyClient("127.0.0.1:50051")
    queue = ActionQueue(client, fs=50.0)
    queue.start(observation, now=0.0, seed=0)     # waits for the first chunk
    step = queue.next(observation, now=0.02)      # never waits: step.action, step.held
"""
from trajcat.serve.client import ActionQueue, CallError, PolicyClient, QueueStep, ServerInfo

__all__ = ["ActionQueue", "CallError", "PolicyClient", "QueueStep", "ServerInfo"]
