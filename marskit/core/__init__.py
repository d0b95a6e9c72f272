"""The foundations every stage stands on: configs, devices, the home folder, atomic writes, checkpoints,
run folders and seeds. They know nothing of environments, data, models or learners."""
