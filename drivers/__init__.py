"""Radio drivers: the CRTP codec, a mocked Crazyradio and a cflib-backed real radio."""
