from marskit_cli.main import main

main()
