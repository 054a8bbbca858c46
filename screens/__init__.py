"""One module per pendant page. Presentation only: screens read the state store and send intents."""
