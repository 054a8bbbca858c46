"""The pendant application: App, CLI, config, state store, jog engine, widgets, embedded simulator."""
