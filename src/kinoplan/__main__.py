from kinoplan.cli import main

raise SystemExit(main())
