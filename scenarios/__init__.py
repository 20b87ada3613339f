"""Package data: the scenario YAML files shipped with ftcbed (`ftcbed list`)."""
