# Placeholder filled in by the runner (grancyl run / validate / analyze).
