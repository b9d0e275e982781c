"""Athletes and their dated measures (body mass, thigh length, moment-arm ratio)."""
